// SPDX-License-Identifier: MIT
#include "tracker/cube_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <stdexcept>

namespace wandrec::tracker {
namespace {

// A previous pose older than this does not seed or disambiguate.
constexpr double kPreviousMaxAge = 0.25;  // s
// Two single-tag solutions closer than this are the same answer.
constexpr double kSameRotationDeg = 8.0;
// Two single-tag solutions at most this far apart may be averaged.
constexpr double kMaxMeanableDeg = 20.0;
constexpr std::size_t kMaxGaps = 256;

Eigen::Isometry3d to_isometry(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat r;
  cv::Rodrigues(rvec, r);
  Eigen::Matrix3d re;
  cv::cv2eigen(r, re);
  Eigen::Vector3d te;
  cv::cv2eigen(tvec, te);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = re;
  T.translation() = te;
  return T;
}

void to_rvec_tvec(const Eigen::Isometry3d& T, cv::Mat& rvec, cv::Mat& tvec) {
  cv::Mat r;
  Eigen::Matrix3d re = T.linear();
  cv::eigen2cv(re, r);
  cv::Rodrigues(r, rvec);
  Eigen::Vector3d te = T.translation();
  cv::eigen2cv(te, tvec);
}

Eigen::Isometry3d mean_pose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  const Eigen::Quaterniond qa(a.linear()), qb(b.linear());
  m.linear() = qa.slerp(0.5, qb).toRotationMatrix();
  m.translation() = 0.5 * (a.translation() + b.translation());
  return m;
}

double rotation_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180.0 / M_PI;
}

struct Problem {
  std::vector<cv::Point3d> object;  // cube frame, mm
  std::vector<cv::Point2d> image;   // pixels
  std::vector<const CubeFace*> faces;
  cv::Mat K;
  cv::Mat dist;
};

// RMS reprojection error of a candidate; infinity when a used face looks
// away from the camera or the cube is behind it.
double candidate_error(const Problem& p, const CameraModel& cam, const Eigen::Isometry3d& T,
                       double edge_mm) {
  if (T.translation().z() <= 0.0) return std::numeric_limits<double>::infinity();
  for (const CubeFace* f : p.faces) {
    const Eigen::Vector3d n = T.linear() * f->normal;
    const Eigen::Vector3d c = T * (f->normal * (edge_mm / 2.0));
    if (n.dot(c) >= 0.0) return std::numeric_limits<double>::infinity();
  }
  double sum = 0.0;
  for (std::size_t i = 0; i < p.object.size(); ++i) {
    const Eigen::Vector3d pc = T * Eigen::Vector3d(p.object[i].x, p.object[i].y, p.object[i].z);
    if (pc.z() <= 0.0) return std::numeric_limits<double>::infinity();
    const Eigen::Vector2d uv = cam.project(pc);
    sum += (uv - Eigen::Vector2d(p.image[i].x, p.image[i].y)).squaredNorm();
  }
  return std::sqrt(sum / static_cast<double>(p.object.size()));
}

Eigen::Isometry3d refine(const Problem& p, const CameraModel& cam, const Eigen::Isometry3d& seed,
                         double seed_err, double edge_mm) {
  cv::Mat rvec, tvec;
  to_rvec_tvec(seed, rvec, tvec);
  cv::solvePnP(p.object, p.image, p.K, p.dist, rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
  const Eigen::Isometry3d refined = to_isometry(rvec, tvec);
  // Refinement never makes it worse (and never flips a face away).
  return candidate_error(p, cam, refined, edge_mm) <= seed_err + 1e-9 ? refined : seed;
}

void erase_face(Problem& p, std::size_t i) {
  p.faces.erase(p.faces.begin() + static_cast<std::ptrdiff_t>(i));
  p.object.erase(p.object.begin() + static_cast<std::ptrdiff_t>(4 * i),
                 p.object.begin() + static_cast<std::ptrdiff_t>(4 * i + 4));
  p.image.erase(p.image.begin() + static_cast<std::ptrdiff_t>(4 * i),
                p.image.begin() + static_cast<std::ptrdiff_t>(4 * i + 4));
}

// Removes tags viewed more obliquely than max_view_deg, then at most one tag
// whose corners disagree with the pose far more than the others' do. Keeps
// at least one tag; returns whether anything was removed.
bool drop_weak_tags(Problem& p, const CameraModel& cam, const Eigen::Isometry3d& T, double edge_mm,
                    double max_view_deg) {
  bool dropped = false;
  std::vector<double> view(p.faces.size());
  for (std::size_t i = 0; i < p.faces.size(); ++i) {
    const Eigen::Vector3d n = T.linear() * p.faces[i]->normal;
    const Eigen::Vector3d c = T * (p.faces[i]->normal * (edge_mm / 2.0));
    view[i] = std::acos(std::clamp(-n.dot(c.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
  }
  const double least = *std::min_element(view.begin(), view.end());
  for (std::size_t i = p.faces.size(); i-- > 0;) {
    if (view[i] > max_view_deg && view[i] > least) {
      erase_face(p, i);
      dropped = true;
    }
  }
  if (p.faces.size() < 3) return dropped;
  std::vector<double> rms(p.faces.size());
  for (std::size_t i = 0; i < p.faces.size(); ++i) {
    double sum = 0.0;
    for (std::size_t k = 4 * i; k < 4 * i + 4; ++k) {
      const Eigen::Vector3d pc = T * Eigen::Vector3d(p.object[k].x, p.object[k].y, p.object[k].z);
      sum += (cam.project(pc) - Eigen::Vector2d(p.image[k].x, p.image[k].y)).squaredNorm();
    }
    rms[i] = std::sqrt(sum / 4.0);
  }
  std::vector<double> sorted = rms;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[sorted.size() / 2];
  const auto worst =
      static_cast<std::size_t>(std::max_element(rms.begin(), rms.end()) - rms.begin());
  if (rms[worst] > 1.0 && rms[worst] > 4.0 * median) {
    erase_face(p, worst);
    dropped = true;
  }
  return dropped;
}

}  // namespace

CubeTracker::CubeTracker(CubeModel cube, CameraModel camera, DetectorSettings settings)
    : cube_(std::move(cube)),
      camera_(std::move(camera)),
      settings_(settings),
      detector_(cube_.family, settings_) {}

CubeTracker::~CubeTracker() = default;

void CubeTracker::reset() {
  previous_.reset();
}

std::vector<TrackGap> CubeTracker::gaps() const {
  return {gaps_.begin(), gaps_.end()};
}

void CubeTracker::end_gap() {
  in_gap_ = false;
}

std::optional<TrackedPose> CubeTracker::reject(double t, std::size_t& counter) {
  ++counter;
  if (!in_gap_) {
    in_gap_ = true;
    ++stats_.gaps;
    gaps_.push_back({t, t, 0});
    if (gaps_.size() > kMaxGaps) gaps_.pop_front();
  }
  gaps_.back().t_last = t;
  ++gaps_.back().frames;
  return std::nullopt;
}

std::optional<TrackedPose> CubeTracker::track(const GrayImage& image, double t) {
  if (image.width != camera_.width || image.height != camera_.height) {
    throw std::invalid_argument("frame is " + std::to_string(image.width) + "x" +
                                std::to_string(image.height) + " but the camera model is " +
                                std::to_string(camera_.width) + "x" +
                                std::to_string(camera_.height));
  }
  ++stats_.frames;
  const std::vector<TagObservation> seen = detector_.detect(image);

  Problem p;
  p.K = (cv::Mat_<double>(3, 3) << camera_.fx, 0, camera_.cx, 0, camera_.fy, camera_.cy, 0, 0, 1);
  p.dist = cv::Mat(1, 5, CV_64F);
  for (int i = 0; i < 5; ++i) p.dist.at<double>(0, i) = camera_.dist[static_cast<std::size_t>(i)];
  for (const TagObservation& o : seen) {
    const CubeFace* f = cube_.face(o.id);
    if (f == nullptr) {
      ++stats_.foreign_tags;
      continue;
    }
    bool duplicate = false;  // the same id twice: a reflection or a misread
    for (const CubeFace* g : p.faces) duplicate = duplicate || g == f;
    if (duplicate) continue;
    p.faces.push_back(f);
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d c = cube_.corner_in_cube(*f, k);
      p.object.emplace_back(c.x(), c.y(), c.z());
      p.image.emplace_back(o.corners[static_cast<std::size_t>(k)][0],
                           o.corners[static_cast<std::size_t>(k)][1]);
    }
  }
  if (p.faces.empty()) return reject(t, stats_.frames_without_tags);

  const bool have_previous = previous_ && std::abs(t - previous_t_) <= kPreviousMaxAge;

  // Candidates: both IPPE solutions of every tag, and the previous pose.
  std::vector<cv::Point3d> square;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d c = cube_.tag_corner(k);
    square.emplace_back(c.x(), c.y(), c.z());
  }
  Eigen::Isometry3d best = Eigen::Isometry3d::Identity();
  double best_err = std::numeric_limits<double>::infinity();
  std::vector<Eigen::Isometry3d> single;  // the solutions of the only tag
  bool mirror_mean = false;               // pose is the mean of both (not refined)
  for (std::size_t i = 0; i < p.faces.size(); ++i) {
    std::vector<cv::Point2d> corners(p.image.begin() + static_cast<std::ptrdiff_t>(4 * i),
                                     p.image.begin() + static_cast<std::ptrdiff_t>(4 * i + 4));
    std::vector<cv::Mat> rvecs, tvecs;
    cv::solvePnPGeneric(square, corners, p.K, p.dist, rvecs, tvecs, false,
                        cv::SOLVEPNP_IPPE_SQUARE);
    for (std::size_t s = 0; s < rvecs.size(); ++s) {
      const Eigen::Isometry3d T =
          to_isometry(rvecs[s], tvecs[s]) * p.faces[i]->cube_from_tag.inverse();
      if (p.faces.size() == 1) single.push_back(T);
      const double e = candidate_error(p, camera_, T, cube_.edge_mm);
      if (e < best_err) {
        best_err = e;
        best = T;
      }
    }
  }
  if (p.faces.size() == 1) {
    // Flip ambiguity of one square: both solutions fit when the view is
    // shallow or the tag small. The previous pose decides; without one see
    // below, never a possibly mirrored orientation.
    std::vector<double> err;
    for (const auto& T : single) err.push_back(candidate_error(p, camera_, T, cube_.edge_mm));
    const double separation =
        single.size() == 2 ? rotation_deg(single[0].linear(), single[1].linear()) : 0.0;
    if (separation > kSameRotationDeg) {
      const double lo = std::min(err[0], err[1]);
      const double hi = std::max(err[0], err[1]);
      if (!(hi > settings_.ambiguity_ratio * std::max(lo, 0.05))) {
        if (!have_previous) {
          // Nearly frontal: the two mirror solutions straddle the truth, so
          // their mean is the better estimate. Far apart: a guess could be
          // a flip, so no pose.
          if (separation > kMaxMeanableDeg) return reject(t, stats_.rejected_ambiguous);
          best = mean_pose(single[0], single[1]);
          best_err = candidate_error(p, camera_, best, cube_.edge_mm);
          mirror_mean = true;
        } else {
          const double d0 = rotation_deg(single[0].linear(), previous_->linear());
          const double d1 = rotation_deg(single[1].linear(), previous_->linear());
          best = d0 <= d1 ? single[0] : single[1];
          best_err = d0 <= d1 ? err[0] : err[1];
        }
      }
    }
  } else if (have_previous) {
    const double e = candidate_error(p, camera_, *previous_, cube_.edge_mm);
    if (e < best_err) {
      best_err = e;
      best = *previous_;
    }
  }
  if (!std::isfinite(best_err)) return reject(t, stats_.rejected_reprojection);

  // One PnP over every corner, seeded with the best candidate.
  Eigen::Isometry3d refined =
      mirror_mean ? best : refine(p, camera_, best, best_err, cube_.edge_mm);
  double err = candidate_error(p, camera_, refined, cube_.edge_mm);
  // Tags seen nearly edge-on have poorly located corners and pull the pose:
  // drop them (and a tag that disagrees with the others) and solve again.
  if (p.faces.size() > 1 &&
      drop_weak_tags(p, camera_, refined, cube_.edge_mm, settings_.max_view_angle_deg)) {
    const double e0 = candidate_error(p, camera_, refined, cube_.edge_mm);
    refined = refine(p, camera_, refined, e0, cube_.edge_mm);
    err = candidate_error(p, camera_, refined, cube_.edge_mm);
  }
  if (!(err <= settings_.max_reprojection_px)) return reject(t, stats_.rejected_reprojection);

  previous_ = refined;
  previous_t_ = t;
  end_gap();

  TrackedPose out;
  Eigen::Isometry3d pose = refined;
  if (camera_.world_from_camera) pose = *camera_.world_from_camera * refined;
  out.sample.t = t;
  out.sample.p = pose.translation();
  out.sample.q = Eigen::Quaterniond(pose.linear()).normalized();
  if (out.sample.q.dot(last_q_) < 0.0) out.sample.q.coeffs() *= -1.0;  // continuous sign
  last_q_ = out.sample.q;
  out.tags_used = static_cast<int>(p.faces.size());
  out.reprojection_error_px = err;
  ++stats_.poses;
  stats_.last_reprojection_px = err;
  reprojection_sum_ += err;
  stats_.mean_reprojection_px = reprojection_sum_ / static_cast<double>(stats_.poses);
  stats_.max_reprojection_px = std::max(stats_.max_reprojection_px, err);
  return out;
}

}  // namespace wandrec::tracker
