# Tuning of the pick-and-place perception (pickplace.perception; the node: pickplace/ros/
# perception_node.py). The belt's rectangle and height and the object kinds come from the cell
# (config/pickplace_cell.yaml, pickplace.perception.from_cell); keys here are those of
# pickplace/perception/config.py DetectorConfig (but belt, object_types) and TrackerConfig.
detector:
  colour_threshold: 60.0     # L1 RGB distance from the belt's median colour that makes an object pixel
  min_pixels: 40
  border_margin_px: 2        # blobs this close to the image or belt edge are cut off: not measured
  box_fill: 0.89             # footprint fill above which a blob is a box (a disc fills pi/4)
  max_size_error: 0.02       # m (length + width) from the nearest kind: beyond, not an object
  report_unmatched: false    # true: report such blobs too, measured, with confidence 0
tracker:
  gate: 0.06                 # m between a prediction and its detection
  min_observations: 2        # frames before a track is published
  max_missed: 3              # frames unseen while in view -> lost
  velocity_window: 0.6       # s of observations the velocity is fitted over
  max_window: 12
  coast_time: 30.0           # s a track is predicted after leaving the camera's view
  belt_margin: 0.05          # m past the belt's rectangle at which a track is forgotten
