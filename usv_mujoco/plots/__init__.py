"""Pictures: the run and task plots, the plot helper process, videos, offscreen rendering."""
