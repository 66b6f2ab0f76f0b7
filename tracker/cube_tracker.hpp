// SPDX-License-Identifier: MIT
#pragma once
// CubeTracker turns grey frames into cube poses: AprilTag detection, corners
// refined at full resolution with their covariance (corner_refine.hpp), then
// one pose over every corner of every visible tag of the cube, each weighted
// by its inverse covariance, seeded by the best of: both IPPE solutions of
// every single tag and the prior (below).
// A single-tag view whose two IPPE solutions explain the corners about
// equally well (flip ambiguity) is resolved by the prior: the pose
// predicted from the last two at constant velocity (motion_prior, the
// default) or the last pose; the prior also seeds the solve and decides
// between groups of tags that disagree, but never enters the solved pose.
// Without a recent pose, two solutions less than 20 degrees apart (a nearly frontal tag) give
// their mean, and solutions further apart give no pose (it could be a flip). Frames without an
// accepted pose yield no sample; the run of such frames is recorded as a gap.
//
// Output: Sample.p = cube centre [mm], Sample.q = orientation of the cube
// frame, both in the camera frame (x right, y down, z forward) or, when the
// camera model has world_from_camera, in that world frame. Sample.v is left
// zero (the pipeline derives velocity, method.md eq. 1).
//
// Ownership/threads: owns its detector; not thread-safe — one thread calls
// track()/stats()/reset() (the detector may use `threads` workers inside
// one track() call).
#include <Eigen/Geometry>
#include <cstddef>
#include <deque>
#include <optional>

#include "pipeline/sample.hpp"
#include "tracker/camera_model.hpp"
#include "tracker/cube_model.hpp"
#include "tracker/detector_settings.hpp"
#include "tracker/gray_image.hpp"
#include "tracker/tag_detector.hpp"

namespace wandrec::tracker {

struct TrackedPose {
  pipeline::Sample sample;
  int tags_used = 0;
  double reprojection_error_px = 0.0;  // RMS over all used corners, precision-weighted
};

// A run of consecutive frames without a pose: first and last frame time.
struct TrackGap {
  double t_first = 0.0;
  double t_last = 0.0;
  std::size_t frames = 0;
};

struct TrackerStats {
  std::size_t frames = 0;
  std::size_t poses = 0;
  std::size_t frames_without_tags = 0;    // no tag of the cube detected
  std::size_t rejected_ambiguous = 0;     // one tag, flip not decidable
  std::size_t rejected_reprojection = 0;  // RMS error above max_reprojection_px
  std::size_t foreign_tags = 0;           // detections with ids not on the cube
  std::size_t gaps = 0;                   // runs of frames without a pose
  // Where the tags were searched (DetectorSettings::roi): frames searched
  // in the predicted region only, and frames whose whole image was searched
  // - without a recent pose to predict from, for the periodic full search,
  // or after the region gave no pose (`roi_fallbacks`, counted in both).
  // Each frame counts once: in roi_frames when its pose came from the region.
  std::size_t roi_frames = 0;
  std::size_t full_frames = 0;
  std::size_t roi_fallbacks = 0;
  // The pixels the tag search ran over, after decimation (w x h / d^2 per
  // search, summed): the search's cost whatever the clock says.
  double searched_pixels = 0.0;
  // Time spent in track() (steady clock, summed over frames): in the tag
  // detector, in the rest (corner refinement and pose), and in all.
  double detect_seconds = 0.0;
  double pose_seconds = 0.0;
  double total_seconds = 0.0;
  double last_reprojection_px = 0.0;
  double mean_reprojection_px = 0.0;  // over all poses
  double max_reprojection_px = 0.0;
};

class CubeTracker {
 public:
  CubeTracker(CubeModel cube, CameraModel camera, DetectorSettings settings);
  ~CubeTracker();
  CubeTracker(const CubeTracker&) = delete;
  CubeTracker& operator=(const CubeTracker&) = delete;

  // The pose of the cube in `image` taken at `t_seconds`, or nullopt (gap).
  // Throws std::invalid_argument when the image size differs from the
  // camera model's or the image geometry is bad.
  std::optional<TrackedPose> track(const GrayImage& image, double t_seconds);

  TrackerStats stats() const { return stats_; }
  // The most recent gaps (at most 256; the one still open included).
  std::vector<TrackGap> gaps() const;
  // Forgets the previous pose (e.g. between takes).
  void reset();

  const CubeModel& cube() const { return cube_; }
  const CameraModel& camera() const { return camera_; }

 private:
  struct Attempt;
  struct Region {
    int x = 0, y = 0, w = 0, h = 0;
    double decimate = 1.0;
  };
  // The pose at time t predicted from the last two poses at constant
  // velocity (translation and rotation), or the last pose when the one
  // before it is missing or more than 0.25 s older. Needs previous_.
  Eigen::Isometry3d predict_pose(double t) const;
  // The cube's image region at time t predicted from the last two poses
  // (predict_pose), or nullopt when it cannot be predicted or would
  // cover most of the frame.
  std::optional<Region> predict_region(double t) const;
  // The image region covering the cube at both poses (camera_from_cube),
  // with margins for the motion between them; nullopt as above.
  std::optional<Region> region_between(const Eigen::Isometry3d& from,
                                       const Eigen::Isometry3d& predicted) const;
  // The decimation of a whole-frame search with no pose to size the tags
  // by: `decimate`, or with the region search on, scaled up with the
  // frame's pixels beyond 640x480 (1280x720: 3 for 2) unless the last such
  // search found nothing.
  double locating_decimation() const;
  Attempt solve(const std::vector<TagObservation>& seen, const GrayImage& image,
                const Eigen::Isometry3d* previous);
  std::optional<TrackedPose> reject(double t, std::size_t& counter);
  // Records an accepted pose (previous pose, statistics) and returns it as
  // a sample in the output frame.
  TrackedPose accept(const Eigen::Isometry3d& camera_from_cube, double err, int tags, double t);
  void end_gap();

  CubeModel cube_;
  CameraModel camera_;
  DetectorSettings settings_;
  TagDetector detector_;
  int refine_cells_ = 0;  // cells across the black square when corners are refined, else 0
  TrackerStats stats_;
  double reprojection_sum_ = 0.0;
  std::deque<TrackGap> gaps_;
  bool in_gap_ = false;
  std::optional<Eigen::Isometry3d> previous_;  // camera_from_cube of the last pose
  double previous_t_ = 0.0;
  std::optional<Eigen::Isometry3d> before_previous_;  // the pose before it
  double before_previous_t_ = 0.0;
  int frames_since_full_ = 0;  // frames since the whole image was last searched
  // The last locating search was coarser than `decimate` and found nothing.
  bool coarse_search_missed_ = false;
  Eigen::Quaterniond last_q_ = Eigen::Quaterniond::Identity();  // sign continuity of outputs
};

}  // namespace wandrec::tracker
