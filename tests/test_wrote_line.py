"""The last line of a command names what it wrote in an order that does not depend on timing."""

import os
import time

from usv_mujoco.cli.options import wrote_line


def test_data_files_in_write_order_then_figures_by_name_whatever_order_they_finished_in(tmp_path):
    start = time.time_ns()
    names = ("track.png", "log.csv", "attitude.png", "summary.json", "speeds.png")
    for k, name in enumerate(names):  # figures finishing before, between and after the data files
        path = tmp_path / name
        path.write_text(name)
        os.utime(path, ns=(start + k * 1_000_000, start + k * 1_000_000))
    line = wrote_line(tmp_path, start)
    assert line == f"wrote 5 files in {tmp_path}: log.csv, summary.json, attitude.png, speeds.png, track.png"
