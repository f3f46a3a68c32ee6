# CGRAS task scene of arm1 in the mixed cell (config/mixed_cell.yaml, launch/cell_mixed.launch):
# config/cgras_scene.yaml with these top-level keys replaced. The tank stands where it does for the
# single arm, seen from arm1's base (both moved by y = +2.4 m: config/mixed_cgras_cell.yaml), so
# every tile pose (tank frame) and joint value of the single arm's scene holds; only the names
# of arm1's links carry its prefix.
base_scene: cgras_scene.yaml
cell_config: mixed_cgras_cell.yaml
camera_frame: arm1_camera_optical_frame
