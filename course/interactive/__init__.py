"""The playgrounds: framework-free controllers (mouse events to solver calls), the views and display lists
they draw, the anywidget canvas (``static/canvas.js``), its static snapshot, and the widgets that wire them.
"""
