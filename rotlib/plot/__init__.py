"""Plots for the course (matplotlib): frames, sequences of rotations, animations.

``import rotlib`` never imports this package, so the core stays free of matplotlib.
The gimbal-lock explorer and accuracy plots live in ``rotlib.plot.gimbal`` and
``rotlib.plot.accuracy``; import them by their full names.
"""

from rotlib.plot.animation import animate_sequence, animation_html, animation_png
from rotlib.plot.frames import (draw_frame, new_axes3d, new_figure, plot_fixed_vs_current,
                                plot_sequence)
from rotlib.plot.paths import animate_paths, plot_tip_paths

__all__ = ["draw_frame", "new_axes3d", "new_figure", "plot_sequence", "plot_fixed_vs_current",
           "animate_sequence", "animation_html", "animation_png", "animate_paths", "plot_tip_paths"]
