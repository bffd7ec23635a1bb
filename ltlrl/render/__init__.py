"""Rendering: DOT text always; the ``dot`` binary runs only when an image file is asked for."""

from ltlrl.render.graphviz import dot_available, render_dot

__all__ = ["dot_available", "render_dot"]
