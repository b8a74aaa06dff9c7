"""Objects in the water: VRX's buoys and markers as data, and the MuJoCo bodies that stand for them."""
