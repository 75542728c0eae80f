# Camera profile of the rendered overhead setup (lfdc.sim.camera.OverheadCamera).
# Copy this file and edit it for another lab: dictionary, marker sizes, table size and the
# corner-marker layout are all the tracker needs to know. Units: metres, pixels, frames.
name: sim_overhead
fps_hint: 30
table:
  width_m: 0.80
  height_m: 0.60
aruco:
  dictionary: DICT_4X4_50
  # ~21 px markers at ~700 px/m: tuning from FINDINGS.md
  # contour refinement halves the heading error of subpix under noise and blur (1.0 vs 2.1 deg)
  corner_refinement: contour
  perspective_remove_ignored_margin_per_cell: 0.3
  error_correction_rate: 1.0
  # windows 3, 13, 23: a single window is 2x faster but misses 5-35 % of markers at noise 8
  adaptive_thresh_win_size_min: 3
  adaptive_thresh_win_size_max: 23
  adaptive_thresh_win_size_step: 10
corner_markers:
  # centred inset_m in from both table edges of their corner, upright (top edge towards +y)
  ids: {lower_left: 46, lower_right: 47, upper_right: 48, upper_left: 49}
  size_m: 0.05
  inset_m: 0.035
robots:
  id_min: 0
  id_max: 39
  size_m: 0.030
homography:
  # static: median of per-frame fits over the first frames that show all four corners
  mode: static
  warmup_frames: 5
tracking:
  # whole-frame marker search once a second (new robots) and when a robot stays lost;
  # otherwise only windows around each robot's predicted position
  full_search_every: 30
  roi_margin_px: 16
  # dropouts up to 1.5 s are bridged; longer ones stay gaps, unless an occluder explains them
  max_gap_frames: 45
  object_downscale: 2
  # a hand or an arm over the table: what it covers is held, not lost
  occluders:
    min_chroma: 0.05    # this far from the table's chromaticity (r, g, b over their sum) is foreign
    min_area_m2: 0.004  # smaller foreign patches are not occluders (a hand is ~0.01)
objects: objects_default.yaml
