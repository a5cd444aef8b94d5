"""Design files shared by the application and reliability tests (one home for each)."""

#: A small but complete design: coarse suspension mesh, 4 modes, 10° angle grid.
#: The whole run takes ~10 s on a quiet machine.
SMALL = """
[geometry.suspension]
element_size = 0.5e-3
hinge_element_size = 0.25e-3
flexure_element_size = 0.15e-3
[modes]
count = 4
[placement]
theta_step_deg = 10.0
[output]
mode_pictures = 2
dpi = 60
figures = true
"""
