"""Analysis: the 3-DOF Fossen model, the comparison with MuJoCo, metrics, identification, recordings."""
