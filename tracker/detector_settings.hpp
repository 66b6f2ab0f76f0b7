// SPDX-License-Identifier: MIT
#pragma once
// AprilTag detector settings and the acceptance limits of the cube pose.
// A plain value type; read from a TOML table (e.g. [detector] of wandrec.toml):
//   decimate = 2.0              # quad_decimate (1 = full resolution)
//   blur = 0.0                  # quad_sigma: Gaussian blur before quad search
//   threads = 1                 # detector worker threads
//   refine_edges = true
//   decode_sharpening = 0.25
//   max_hamming = 1             # bit errors accepted per tag (0..2)
//   min_decision_margin = 20.0  # weaker detections are ignored
//   max_reprojection_px = 3.0   # a pose with larger RMS error is rejected
//   ambiguity_ratio = 2.0       # one tag: reject unless the second-best PnP
//                               # solution's error is this many times worse
//                               # (or a recent pose decides between them)
//   refine_corners = true       # sub-pixel corners from the tag edges on the
//                               # full-resolution image (tracker/corner_refine.hpp)
//   roi = true                  # detect in the cube's predicted image region
//   roi_full_frame_every = 30   # ... but search the whole frame at least every N frames
//   roi_tag_px = 24.0           # the region is decimated so a tag is about this many px
//   motion_prior = true         # match detections against the pose predicted at
//                               # constant velocity, not the last pose
#include "common/toml_reader.hpp"

namespace wandrec::tracker {

struct DetectorSettings {
  double decimate = 2.0;
  double blur = 0.0;
  int threads = 1;
  bool refine_edges = true;
  double decode_sharpening = 0.25;
  int max_hamming = 1;
  double min_decision_margin = 20.0;
  double max_reprojection_px = 3.0;
  double ambiguity_ratio = 2.0;
  bool refine_corners = true;
  // Region-of-interest tracking (docs/tracking.md, Where the cube is): with
  // a recent pose, detect only in the predicted image region of the cube,
  // decimated so that a tag's black square is about roi_tag_px pixels
  // across (never below 1); the whole frame is searched when there is no
  // recent pose and when the region gave no pose (at `decimate` scaled up
  // with the frame's pixels beyond 640x480, 3 for 2 at 1280x720, and at
  // `decimate` after such a search found nothing), and (at the region's
  // decimation, never finer than `decimate`) at least every
  // roi_full_frame_every frames (1 = always).
  bool roi = true;
  int roi_full_frame_every = 30;
  double roi_tag_px = 24.0;
  // Motion prior (docs/tracking.md): with the last two poses recent, the
  // flip of a single tag, the seed of the solve and the choice between tag
  // groups that disagree go by the pose extrapolated to the frame's time at
  // constant velocity; false: by the last pose. Either only chooses among
  // the detections' own solutions, so neither adds lag.
  bool motion_prior = true;
};

DetectorSettings detector_settings_from_toml(wandrec::TomlReader& r);

}  // namespace wandrec::tracker
