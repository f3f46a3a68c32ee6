"""The mixed cell: CGRAS on one arm and the conveyor pick-and-place on another, in one world.

Its cell is config/mixed_cell.yaml (a composition, `arm_commander.cell.compose`), its launch file
launch/cell_mixed.launch, its mission `mixed_cell.ros.mission` (each application's part of the
mission and of its outputs is that application's arm role: `cgras.ros.mission_roles`,
`pickplace.ros.mission_roles`).
"""
