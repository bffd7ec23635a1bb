"""Rendering: DOT text always; the ``dot`` binary runs only when an image file is asked for.

Grid pictures (scenarios, plans) and learning curves use matplotlib, imported lazily.
"""

from ltlrl.render.graphviz import dot_available, render_dot
from ltlrl.render.grid import draw_plan, draw_scenario, to_ascii
from ltlrl.render.notebook import svg_of

__all__ = ["dot_available", "draw_plan", "draw_scenario", "render_dot", "svg_of", "to_ascii"]
