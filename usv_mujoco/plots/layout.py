"""Figure margins fixed in inches, for the plots a run or a comparison writes every time.

matplotlib's ``tight_layout`` measures every tick label and title before the
figure is drawn, which costs about as much as drawing it (a third of a run's
plotting time). The run and comparison figures have a known structure (axes in
rows or a grid, y tick labels of a few characters, a title of a few lines), so
their margins are set here, in inches, from that structure instead:

- **left** [in]: a y label and tick labels of up to 8 characters (``-1000.00``);
- **top** [in]: the figure title's lines, and a panel title on the first row;
- **gaps** [in]: between rows, room for an x axis' tick labels and label
  where each axes has its own, and for a panel title on the row below;
- **bottom** [in]: the last row's tick labels and x label.

``tests/test_run_plots.py`` draws the figures and checks that no text leaves
the figure or runs into another axes.
"""

from __future__ import annotations

__all__ = ["TITLE_LINE", "fix_margins", "place_grid", "place_rows"]

#: height of one line of a figure title at 11 pt, with its spacing [in]
TITLE_LINE = 0.21
#: height of a panel (axes) title at 9-10 pt [in]
PANEL_TITLE = 0.26
#: a y label and tick labels of up to 8 characters at 10 pt [in]
LEFT = 1.0
#: to the right edge, with room for the last x tick label [in]
RIGHT = 0.25
#: the x tick labels and the x label under an axes [in]
X_AXIS = 0.55
#: between rows that share their x axis (no tick labels in between) [in]
SHARED_GAP = 0.15


def title_height(fig) -> float:
    """The figure title's height with its pads [in]: above it, and below it for the half of a y tick label
    that reaches above the axes' top."""
    title = fig.get_suptitle()
    return 0.2 + TITLE_LINE * (title.count("\n") + 1) if title else 0.2


def fix_margins(fig, left: float, right: float, top: float, bottom: float, hgap: float = 0.0,
                wgap: float = 0.0, nrows: int = 1, ncols: int = 1) -> None:  # fmt: skip
    """Set the subplot margins and the gaps between ``nrows`` × ``ncols`` cells in inches (not fractions)."""
    width, height = fig.get_size_inches()
    cell_h = (height - top - bottom - (nrows - 1) * hgap) / nrows
    cell_w = (width - left - right - (ncols - 1) * wgap) / ncols
    if cell_h <= 0 or cell_w <= 0:
        raise ValueError(f"a {width:g} x {height:g} in figure has no room for {nrows} x {ncols} axes in these margins")
    fig.subplots_adjust(left=left / width, right=1 - right / width, top=1 - top / height, bottom=bottom / height,
                        hspace=hgap / cell_h, wspace=wgap / cell_w)  # fmt: skip


def place_rows(fig, axes) -> None:
    """Lay out a column of ``axes`` sharing their x axis (tick labels on the last row only)."""
    titled = [bool(a.get_title()) for a in axes]
    top = title_height(fig) + (PANEL_TITLE if titled[0] else 0.0)
    gap = SHARED_GAP + (PANEL_TITLE if any(titled[1:]) else 0.0)
    fix_margins(fig, LEFT, RIGHT, top, X_AXIS + 0.05, hgap=gap, nrows=len(axes))


def place_grid(fig, nrows: int, ncols: int, right: float = RIGHT) -> None:
    """Lay out ``nrows`` × ``ncols`` axes that each have x tick labels, an x label and a panel title room."""
    top = title_height(fig) + PANEL_TITLE
    fix_margins(fig, LEFT, right, top, X_AXIS + 0.05, hgap=X_AXIS + PANEL_TITLE + 0.1, wgap=LEFT, nrows=nrows,
                ncols=ncols)  # fmt: skip
