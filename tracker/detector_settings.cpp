// SPDX-License-Identifier: MIT
#include "tracker/detector_settings.hpp"

namespace wandrec::tracker {

DetectorSettings detector_settings_from_toml(wandrec::TomlReader& r) {
  DetectorSettings s;
  s.decimate = r.get("decimate", s.decimate);
  if (!(s.decimate >= 1.0 && s.decimate <= 8.0)) r.fail("decimate", "must be 1..8");
  s.blur = r.get("blur", s.blur);
  if (!(s.blur >= 0.0 && s.blur <= 10.0)) r.fail("blur", "must be 0..10");
  s.threads = r.get("threads", s.threads);
  if (s.threads < 1 || s.threads > 64) r.fail("threads", "must be 1..64");
  s.refine_edges = r.get("refine_edges", s.refine_edges);
  s.decode_sharpening = r.get("decode_sharpening", s.decode_sharpening);
  if (!(s.decode_sharpening >= 0.0 && s.decode_sharpening <= 10.0)) {
    r.fail("decode_sharpening", "must be 0..10");
  }
  s.max_hamming = r.get("max_hamming", s.max_hamming);
  if (s.max_hamming < 0 || s.max_hamming > 2) r.fail("max_hamming", "must be 0..2");
  s.min_decision_margin = r.get("min_decision_margin", s.min_decision_margin);
  if (!(s.min_decision_margin >= 0.0)) r.fail("min_decision_margin", "must be >= 0");
  s.max_reprojection_px = r.get("max_reprojection_px", s.max_reprojection_px);
  if (!(s.max_reprojection_px > 0.0)) r.fail("max_reprojection_px", "must be > 0");
  s.ambiguity_ratio = r.get("ambiguity_ratio", s.ambiguity_ratio);
  if (!(s.ambiguity_ratio >= 1.0)) r.fail("ambiguity_ratio", "must be >= 1");
  s.refine_corners = r.get("refine_corners", s.refine_corners);
  s.roi = r.get("roi", s.roi);
  s.roi_full_frame_every = r.get("roi_full_frame_every", s.roi_full_frame_every);
  if (s.roi_full_frame_every < 1 || s.roi_full_frame_every > 100000) {
    r.fail("roi_full_frame_every", "must be 1..100000 frames");
  }
  s.roi_tag_px = r.get("roi_tag_px", s.roi_tag_px);
  if (!(s.roi_tag_px >= 8.0 && s.roi_tag_px <= 200.0)) r.fail("roi_tag_px", "must be 8..200 px");
  s.motion_prior = r.get("motion_prior", s.motion_prior);
  r.finish();
  return s;
}

}  // namespace wandrec::tracker
