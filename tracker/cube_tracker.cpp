// SPDX-License-Identifier: MIT
#include "tracker/cube_tracker.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <stdexcept>

#include "tracker/corner_refine.hpp"
#include "tracker/pose_convert.hpp"

namespace wandrec::tracker {
namespace {

// A previous pose older than this does not seed or disambiguate.
constexpr double kPreviousMaxAge = 0.25;  // s
// Two single-tag solutions closer than this are the same answer.
constexpr double kSameRotationDeg = 8.0;
// Two single-tag solutions at most this far apart may be averaged.
constexpr double kMaxMeanableDeg = 20.0;
// A predicted pose whose distances to two single-tag solutions differ by
// less than this share of their separation lies between them.
constexpr double kPriorTieShare = 0.3;
constexpr std::size_t kMaxGaps = 256;
// Two tags of one cube place its centre within this of each other (any of
// their two single-tag solutions); the cube is 50 mm across.
constexpr double kAgreeMm = 20.0;
// Expected error of a detector corner that was not refined (px): at a
// decimation of 2 they scatter by a few tenths of a pixel, more on
// oblique tags.
constexpr double kDetectorCornerSigma = 0.5;
// A refined tag whose mean squared normalised residual (per coordinate)
// exceeds this is not trusted: its corners are 5 standard deviations off.
constexpr double kInconsistentChi2 = 25.0;
// The predicted region of the cube grows by this many pixels, this part of
// its size and this part of the predicted motion since the last pose on
// every side (the error of a constant-velocity prediction of a hand).
constexpr double kRegionMarginPx = 12.0;
constexpr double kRegionMarginOfSize = 0.25;
constexpr double kRegionMarginOfMotion = 0.5;
// A region covering more of the frame than this is not worth cropping.
constexpr double kRegionMaxAreaShare = 0.6;
// The frame size `decimate` is meant for in a search with no pose to go by.
constexpr double kLocatingReferenceWidth = 640.0;
constexpr double kLocatingReferenceHeight = 480.0;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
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
  std::vector<cv::Point3d> object;    // cube frame, mm
  std::vector<cv::Point2d> image;     // pixels
  std::vector<Eigen::Matrix2d> info;  // per image point: inverse covariance, 1/px^2
  std::vector<cv::Point2d> detected;  // per image point: the detector's corner
  std::vector<bool> refined;          // per face: corners refined
  std::vector<const CubeFace*> faces;
  cv::Mat K;
  cv::Mat dist;
};

// Reprojection error of a candidate: the RMS over all corners, each
// weighted by its precision (the trace of its inverse covariance), so that
// corners trusted little count little; infinity when a used face looks
// away from the camera or the cube is behind it.
double candidate_error(const Problem& p, const CameraModel& cam, const Eigen::Isometry3d& T,
                       double edge_mm) {
  if (T.translation().z() <= 0.0) return std::numeric_limits<double>::infinity();
  for (const CubeFace* f : p.faces) {
    const Eigen::Vector3d n = T.linear() * f->normal;
    const Eigen::Vector3d c = T * (f->normal * (edge_mm / 2.0));
    if (n.dot(c) >= 0.0) return std::numeric_limits<double>::infinity();
  }
  double sum = 0.0, weights = 0.0;
  for (std::size_t i = 0; i < p.object.size(); ++i) {
    const Eigen::Vector3d pc = T * Eigen::Vector3d(p.object[i].x, p.object[i].y, p.object[i].z);
    if (pc.z() <= 0.0) return std::numeric_limits<double>::infinity();
    const Eigen::Vector2d uv = cam.project(pc);
    const double w = p.info[i].trace();
    sum += w * (uv - Eigen::Vector2d(p.image[i].x, p.image[i].y)).squaredNorm();
    weights += w;
  }
  return std::sqrt(sum / weights);
}

// Weighted squared reprojection error: every corner's residual against its
// covariance (Mahalanobis), summed.
double weighted_cost(const Problem& p, const CameraModel& cam, const Eigen::Isometry3d& T) {
  double cost = 0.0;
  for (std::size_t i = 0; i < p.object.size(); ++i) {
    const Eigen::Vector3d pc = T * Eigen::Vector3d(p.object[i].x, p.object[i].y, p.object[i].z);
    if (pc.z() <= 0.0) return std::numeric_limits<double>::infinity();
    const Eigen::Vector2d r = cam.project(pc) - Eigen::Vector2d(p.image[i].x, p.image[i].y);
    cost += r.dot(p.info[i] * r);
  }
  return cost;
}

// Levenberg-Marquardt over the pose (a rotation and a translation applied
// on the left), minimising weighted_cost from `seed`.
Eigen::Isometry3d solve_weighted(const Problem& p, const CameraModel& cam, Eigen::Isometry3d T) {
  double cost = weighted_cost(p, cam, T);
  if (!std::isfinite(cost)) return T;
  double lambda = 1e-3;
  for (int it = 0; it < 30; ++it) {
    Eigen::Matrix<double, 6, 6> JtJ = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> Jtr = Eigen::Matrix<double, 6, 1>::Zero();
    for (std::size_t i = 0; i < p.object.size(); ++i) {
      const Eigen::Vector3d pc = T * Eigen::Vector3d(p.object[i].x, p.object[i].y, p.object[i].z);
      const Eigen::Vector2d r = cam.project(pc) - Eigen::Vector2d(p.image[i].x, p.image[i].y);
      // d(pixel)/d(camera point), numerically (covers the distortion).
      Eigen::Matrix<double, 2, 3> Jp;
      for (int a = 0; a < 3; ++a) {
        Eigen::Vector3d d = Eigen::Vector3d::Zero();
        d[a] = 1e-4 * std::max(1.0, pc.norm());
        Jp.col(a) = (cam.project(pc + d) - cam.project(pc - d)) / (2.0 * d[a]);
      }
      Eigen::Matrix<double, 3, 6> Jx;
      Jx.leftCols<3>() << 0, pc.z(), -pc.y(), -pc.z(), 0, pc.x(), pc.y(), -pc.x(), 0;
      Jx.rightCols<3>() = Eigen::Matrix3d::Identity();
      const Eigen::Matrix<double, 2, 6> J = Jp * Jx;
      JtJ += J.transpose() * p.info[i] * J;
      Jtr += J.transpose() * p.info[i] * r;
    }
    bool improved = false;
    for (int tries = 0; tries < 8 && !improved; ++tries) {
      Eigen::Matrix<double, 6, 6> A = JtJ;
      A.diagonal() *= 1.0 + lambda;
      const Eigen::Matrix<double, 6, 1> delta = -A.ldlt().solve(Jtr);
      Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
      const Eigen::Vector3d w = delta.head<3>();
      if (w.norm() > 0.0)
        step.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
      step.translation() = delta.tail<3>();
      const Eigen::Isometry3d next = step * T;
      const double c = weighted_cost(p, cam, next);
      if (c < cost) {
        const double gain = cost - c;
        T = next;
        cost = c;
        lambda = std::max(lambda / 10.0, 1e-9);
        improved = true;
        if (gain < 1e-10 * std::max(1.0, cost) || delta.norm() < 1e-10) return T;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;
  }
  return T;
}

Eigen::Isometry3d refine(const Problem& p, const CameraModel& cam, const Eigen::Isometry3d& seed,
                         double edge_mm) {
  const Eigen::Isometry3d refined = solve_weighted(p, cam, seed);
  // Refinement never makes it worse (and never flips a face away).
  if (!std::isfinite(candidate_error(p, cam, refined, edge_mm))) return seed;
  return weighted_cost(p, cam, refined) <= weighted_cost(p, cam, seed) + 1e-12 ? refined : seed;
}

void erase_face(Problem& p, std::size_t i) {
  p.faces.erase(p.faces.begin() + static_cast<std::ptrdiff_t>(i));
  p.object.erase(p.object.begin() + static_cast<std::ptrdiff_t>(4 * i),
                 p.object.begin() + static_cast<std::ptrdiff_t>(4 * i + 4));
  p.image.erase(p.image.begin() + static_cast<std::ptrdiff_t>(4 * i),
                p.image.begin() + static_cast<std::ptrdiff_t>(4 * i + 4));
  p.info.erase(p.info.begin() + static_cast<std::ptrdiff_t>(4 * i),
               p.info.begin() + static_cast<std::ptrdiff_t>(4 * i + 4));
  p.detected.erase(p.detected.begin() + static_cast<std::ptrdiff_t>(4 * i),
                   p.detected.begin() + static_cast<std::ptrdiff_t>(4 * i + 4));
  p.refined.erase(p.refined.begin() + static_cast<std::ptrdiff_t>(i));
}

Eigen::Matrix2d detector_info() {
  return Eigen::Matrix2d::Identity() / (kDetectorCornerSigma * kDetectorCornerSigma);
}

// With 2+ tags in view, a refined tag whose corners disagree with the pose
// far beyond their covariance (the refinement locked onto something else)
// falls back to the detector's corners; returns whether one did.
bool revert_inconsistent_tags(Problem& p, const CameraModel& cam, const Eigen::Isometry3d& T) {
  if (p.faces.size() < 2) return false;
  bool reverted = false;
  for (std::size_t f = 0; f < p.faces.size(); ++f) {
    if (!p.refined[f]) continue;
    double chi2 = 0.0;
    for (std::size_t k = 4 * f; k < 4 * f + 4; ++k) {
      const Eigen::Vector3d pc = T * Eigen::Vector3d(p.object[k].x, p.object[k].y, p.object[k].z);
      const Eigen::Vector2d r = cam.project(pc) - Eigen::Vector2d(p.image[k].x, p.image[k].y);
      chi2 += r.dot(p.info[k] * r);
    }
    if (chi2 / 8.0 <= kInconsistentChi2) continue;
    for (std::size_t k = 4 * f; k < 4 * f + 4; ++k) {
      p.image[k] = p.detected[k];
      p.info[k] = detector_info();
    }
    p.refined[f] = false;
    reverted = true;
  }
  return reverted;
}

// Removes, with 3+ tags in view, at most one tag whose corners disagree
// with the pose far more than the others' do; returns whether it did.
bool drop_outlier_tag(Problem& p, const CameraModel& cam, const Eigen::Isometry3d& T) {
  if (p.faces.size() < 3) return false;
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
    return true;
  }
  return false;
}

// The corners of every known tag in `seen` (a repeated id included), as
// 3D-2D pairs with their
// inverse covariances; tags of other cubes are counted in `foreign`.
// With black_cells > 0 the corners are refined on the full-resolution
// image (corner_refine.hpp); a tag the refinement gives up on keeps the
// detector's corners at kDetectorCornerSigma.
Problem observe(const std::vector<TagObservation>& seen, const GrayImage& image,
                const CubeModel& cube, const CameraModel& camera, int black_cells,
                std::size_t& foreign) {
  Problem p;
  p.K = (cv::Mat_<double>(3, 3) << camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  p.dist = cv::Mat(1, 5, CV_64F);
  for (int i = 0; i < 5; ++i) p.dist.at<double>(0, i) = camera.dist[static_cast<std::size_t>(i)];
  for (const TagObservation& o : seen) {
    const CubeFace* f = cube.face(o.id);
    if (f == nullptr) {
      ++foreign;
      continue;
    }
    p.faces.push_back(f);
    const std::optional<RefinedCorners> r =
        black_cells > 0 ? refine_corners(image, camera, o.corners, black_cells) : std::nullopt;
    p.refined.push_back(r.has_value());
    for (std::size_t k = 0; k < 4; ++k) {
      const Eigen::Vector3d c = cube.corner_in_cube(*f, static_cast<int>(k));
      p.object.emplace_back(c.x(), c.y(), c.z());
      p.detected.emplace_back(o.corners[k][0], o.corners[k][1]);
      if (r) {
        p.image.emplace_back(r->px[k].x(), r->px[k].y());
        p.info.emplace_back(r->cov[k].inverse());
      } else {
        p.image.push_back(p.detected.back());
        p.info.push_back(detector_info());
      }
    }
  }
  return p;
}

// Both IPPE solutions of tag i of the problem, as camera_from_cube.
std::vector<Eigen::Isometry3d> tag_solutions(const Problem& p, const CubeModel& cube,
                                             std::size_t i) {
  std::vector<cv::Point3d> square;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d c = cube.tag_corner(k);
    square.emplace_back(c.x(), c.y(), c.z());
  }
  std::vector<cv::Point2d> corners(p.image.begin() + static_cast<std::ptrdiff_t>(4 * i),
                                   p.image.begin() + static_cast<std::ptrdiff_t>(4 * i + 4));
  std::vector<cv::Mat> rvecs, tvecs;
  cv::solvePnPGeneric(square, corners, p.K, p.dist, rvecs, tvecs, false, cv::SOLVEPNP_IPPE_SQUARE);
  std::vector<Eigen::Isometry3d> out;
  for (std::size_t s = 0; s < rvecs.size(); ++s) {
    out.push_back(to_isometry(rvecs[s], tvecs[s]) * p.faces[i]->cube_from_tag.inverse());
  }
  return out;
}

// With 2+ tags in view, keeps the largest group of tags that place the
// cube's centre alike (some solution of each within kAgreeMm of some
// solution of another in the group): a copy of one of the cube's ids
// elsewhere in the view (a printout, a second cube with the same ids)
// then cannot join the pose, whether or not the cube shows the same id.
// Among groups of the same size the one that places the cube where the
// previous pose had it wins; returns false when none does or more than one
// does (two tags that disagree, no recent pose): no pose can be trusted.
bool keep_agreeing_tags(Problem& p, const CubeModel& cube, const Eigen::Isometry3d* previous) {
  const std::size_t n = p.faces.size();
  if (n < 2) return true;
  std::vector<std::vector<Eigen::Isometry3d>> sol(n);
  for (std::size_t i = 0; i < n; ++i) sol[i] = tag_solutions(p, cube, i);
  auto agree = [&sol](std::size_t i, std::size_t j) {
    for (const auto& a : sol[i]) {
      for (const auto& b : sol[j]) {
        if ((a.translation() - b.translation()).norm() < kAgreeMm) return true;
      }
    }
    return false;
  };
  auto near_previous = [&](const std::vector<std::size_t>& g) {
    if (previous == nullptr) return false;
    for (std::size_t i : g) {
      for (const auto& a : sol[i]) {
        if ((a.translation() - previous->translation()).norm() < kAgreeMm) return true;
      }
    }
    return false;
  };
  std::vector<std::vector<std::size_t>> groups(n);
  std::size_t best = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      if (i == j || agree(i, j)) groups[i].push_back(j);
    }
    if (groups[i].size() > groups[best].size()) best = i;
  }
  std::vector<std::size_t> rivals;  // distinct groups of the largest size
  for (std::size_t i = 0; i < n; ++i) {
    if (groups[i].size() != groups[best].size()) continue;
    bool seen = false;
    for (std::size_t r : rivals) seen = seen || groups[r] == groups[i];
    if (!seen) rivals.push_back(i);
  }
  if (rivals.size() > 1) {
    std::size_t chosen = n, votes = 0;
    for (std::size_t r : rivals) {
      if (near_previous(groups[r])) {
        chosen = r;
        ++votes;
      }
    }
    if (votes != 1) return false;
    best = chosen;
  }
  for (std::size_t i = n; i-- > 0;) {
    if (std::find(groups[best].begin(), groups[best].end(), i) == groups[best].end()) {
      erase_face(p, i);
    }
  }
  return true;
}

// Keeps the first of tags with the same id (a reflection or a misread).
void drop_duplicate_ids(Problem& p) {
  for (std::size_t i = p.faces.size(); i-- > 1;) {
    if (std::find(p.faces.begin(), p.faces.begin() + static_cast<std::ptrdiff_t>(i), p.faces[i]) !=
        p.faces.begin() + static_cast<std::ptrdiff_t>(i)) {
      erase_face(p, i);
    }
  }
}

// The starting pose for the refinement and its reprojection error.
struct Choice {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  double err = std::numeric_limits<double>::infinity();
  std::vector<Eigen::Isometry3d> single;  // both solutions of the only tag
  bool mirror_mean = false;               // pose is the mean of both (not refined)
  bool ambiguous = false;                 // one tag, flip not decidable: no pose
};

// The best of both IPPE solutions of every tag (by reprojection of all
// corners), and of the previous pose when there is one.
Choice best_candidate(const Problem& p, const CubeModel& cube, const CameraModel& camera,
                      const Eigen::Isometry3d* previous) {
  std::vector<cv::Point3d> square;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d c = cube.tag_corner(k);
    square.emplace_back(c.x(), c.y(), c.z());
  }
  Choice c;
  for (std::size_t i = 0; i < p.faces.size(); ++i) {
    std::vector<cv::Point2d> corners(p.image.begin() + static_cast<std::ptrdiff_t>(4 * i),
                                     p.image.begin() + static_cast<std::ptrdiff_t>(4 * i + 4));
    std::vector<cv::Mat> rvecs, tvecs;
    cv::solvePnPGeneric(square, corners, p.K, p.dist, rvecs, tvecs, false,
                        cv::SOLVEPNP_IPPE_SQUARE);
    for (std::size_t s = 0; s < rvecs.size(); ++s) {
      const Eigen::Isometry3d T =
          to_isometry(rvecs[s], tvecs[s]) * p.faces[i]->cube_from_tag.inverse();
      if (p.faces.size() == 1) c.single.push_back(T);
      const double e = candidate_error(p, camera, T, cube.edge_mm);
      if (e < c.err) {
        c.err = e;
        c.pose = T;
      }
    }
  }
  if (p.faces.size() > 1 && previous != nullptr) {
    const double e = candidate_error(p, camera, *previous, cube.edge_mm);
    if (e < c.err) {
      c.err = e;
      c.pose = *previous;
    }
  }
  return c;
}

// Flip ambiguity of one square: both solutions fit when the view is
// shallow or the tag small. The prior (the previous or the predicted pose)
// decides; without one, a nearly frontal view takes the mean of the two
// mirror solutions (they straddle the truth), and a view where they are
// far apart gives no pose rather than a possibly mirrored orientation. A
// predicted pose (motion prior) about as near to both as to either says
// the truth lies between them: the same rule as without a prior.
void resolve_single_tag(const Problem& p, const CubeModel& cube, const CameraModel& camera,
                        const DetectorSettings& settings, const Eigen::Isometry3d* previous,
                        Choice& c) {
  std::vector<double> err;
  for (const auto& T : c.single) err.push_back(candidate_error(p, camera, T, cube.edge_mm));
  const double separation =
      c.single.size() == 2 ? rotation_deg(c.single[0].linear(), c.single[1].linear()) : 0.0;
  if (!(separation > kSameRotationDeg)) return;
  const double lo = std::min(err[0], err[1]);
  const double hi = std::max(err[0], err[1]);
  if (hi > settings.ambiguity_ratio * std::max(lo, 0.05)) return;  // one clearly fits better
  double d0 = 0.0, d1 = 0.0;
  if (previous != nullptr) {
    d0 = rotation_deg(c.single[0].linear(), previous->linear());
    d1 = rotation_deg(c.single[1].linear(), previous->linear());
  }
  const bool between = previous != nullptr && settings.motion_prior &&
                       std::abs(d0 - d1) < kPriorTieShare * separation;
  if (previous == nullptr || between) {
    if (separation > kMaxMeanableDeg) {
      c.ambiguous = true;
      return;
    }
    c.pose = mean_pose(c.single[0], c.single[1]);
    c.err = candidate_error(p, camera, c.pose, cube.edge_mm);
    c.mirror_mean = true;
    return;
  }
  c.pose = d0 <= d1 ? c.single[0] : c.single[1];
  c.err = d0 <= d1 ? err[0] : err[1];
}

// One weighted solve over every corner, seeded with the choice. A refined
// tag that disagrees with it beyond its covariance takes the detector's
// corners, and a tag that disagrees with the others (3+ in view) is
// dropped, each followed by a new solve. Returns the refined pose; `err`
// becomes its reprojection error (candidate_error).
Eigen::Isometry3d refine_choice(Problem& p, const CubeModel& cube, const CameraModel& camera,
                                const Choice& c, double& err) {
  Eigen::Isometry3d refined = c.mirror_mean ? c.pose : refine(p, camera, c.pose, cube.edge_mm);
  if (revert_inconsistent_tags(p, camera, refined)) {
    refined = refine(p, camera, refined, cube.edge_mm);
  }
  if (drop_outlier_tag(p, camera, refined)) refined = refine(p, camera, refined, cube.edge_mm);
  err = candidate_error(p, camera, refined, cube.edge_mm);
  return refined;
}

}  // namespace

CubeTracker::CubeTracker(CubeModel cube, CameraModel camera, DetectorSettings settings)
    : cube_(std::move(cube)),
      camera_(std::move(camera)),
      settings_(settings),
      detector_(cube_.family, settings_) {
  const apriltag_family_t& fam = detector_.family();
  // Refinable: a black square framed by a one-cell white border.
  const bool framed = !fam.reversed_border && fam.total_width == fam.width_at_border + 2;
  refine_cells_ = settings_.refine_corners && framed ? fam.width_at_border : 0;
}

CubeTracker::~CubeTracker() = default;

void CubeTracker::reset() {
  previous_.reset();
  before_previous_.reset();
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

struct CubeTracker::Attempt {
  enum class Result { pose, no_tags, ambiguous, reprojection };
  Result result = Result::no_tags;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  double err = 0.0;
  int tags = 0;
  std::size_t foreign = 0;
};

// The pose from one set of detections (no statistics touched).
CubeTracker::Attempt CubeTracker::solve(const std::vector<TagObservation>& seen,
                                        const GrayImage& image, const Eigen::Isometry3d* previous) {
  Attempt a;
  Problem p = observe(seen, image, cube_, camera_, refine_cells_, a.foreign);
  if (p.faces.empty()) return a;
  a.result = Attempt::Result::reprojection;
  if (!keep_agreeing_tags(p, cube_, previous)) return a;
  drop_duplicate_ids(p);
  Choice c = best_candidate(p, cube_, camera_, previous);
  if (p.faces.size() == 1) resolve_single_tag(p, cube_, camera_, settings_, previous, c);
  if (c.ambiguous) {
    a.result = Attempt::Result::ambiguous;
    return a;
  }
  if (!std::isfinite(c.err)) return a;
  a.pose = refine_choice(p, cube_, camera_, c, a.err);
  if (!(a.err <= settings_.max_reprojection_px)) return a;
  a.result = Attempt::Result::pose;
  a.tags = static_cast<int>(p.faces.size());
  return a;
}

Eigen::Isometry3d CubeTracker::predict_pose(double t) const {
  Eigen::Isometry3d predicted = *previous_;
  if (!before_previous_) return predicted;
  const double dt = previous_t_ - before_previous_t_;
  if (!(dt > 0.0 && dt <= kPreviousMaxAge)) return predicted;
  const double a = (t - previous_t_) / dt;
  predicted.translation() += a * (previous_->translation() - before_previous_->translation());
  const Eigen::AngleAxisd turn(previous_->linear() * before_previous_->linear().transpose());
  predicted.linear() =
      Eigen::AngleAxisd(a * turn.angle(), turn.axis()).toRotationMatrix() * previous_->linear();
  return predicted;
}

std::optional<CubeTracker::Region> CubeTracker::predict_region(double t) const {
  if (!previous_) return std::nullopt;
  return region_between(*previous_, predict_pose(t));
}

std::optional<CubeTracker::Region> CubeTracker::region_between(
    const Eigen::Isometry3d& from, const Eigen::Isometry3d& predicted) const {
  const double h = cube_.edge_mm / 2.0;
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  const std::array<const Eigen::Isometry3d*, 2> ends{&from, &predicted};
  for (const Eigen::Isometry3d* T : ends) {
    for (int v = 0; v < 8; ++v) {
      const Eigen::Vector3d corner((v & 1) != 0 ? h : -h, (v & 2) != 0 ? h : -h,
                                   (v & 4) != 0 ? h : -h);
      const Eigen::Vector3d pc = *T * corner;
      if (pc.z() < 0.5 * cube_.edge_mm) return std::nullopt;  // at or behind the camera
      const Eigen::Vector2d uv = camera_.project(pc);
      if (!uv.allFinite()) return std::nullopt;
      x0 = std::min(x0, uv.x());
      x1 = std::max(x1, uv.x());
      y0 = std::min(y0, uv.y());
      y1 = std::max(y1, uv.y());
    }
  }
  const Eigen::Vector2d moved =
      camera_.project(predicted.translation()) - camera_.project(from.translation());
  const double margin = kRegionMarginPx + kRegionMarginOfSize * std::max(x1 - x0, y1 - y0) +
                        kRegionMarginOfMotion * moved.norm();
  const double w = camera_.width, hgt = camera_.height;
  x0 = std::clamp(std::floor(x0 - margin), 0.0, w);
  y0 = std::clamp(std::floor(y0 - margin), 0.0, hgt);
  x1 = std::clamp(std::ceil(x1 + margin) + 1.0, 0.0, w);
  y1 = std::clamp(std::ceil(y1 + margin) + 1.0, 0.0, hgt);
  if ((x1 - x0) * (y1 - y0) > kRegionMaxAreaShare * w * hgt) return std::nullopt;
  Region r;
  r.x = static_cast<int>(x0);
  r.y = static_cast<int>(y0);
  r.w = static_cast<int>(x1 - x0);
  r.h = static_cast<int>(y1 - y0);
  if (r.w <= 0 || r.h <= 0) return std::nullopt;  // predicted wholly outside the frame
  // A tag's black square, frontal, at the predicted distance.
  const double tag_px =
      std::min(camera_.fx, camera_.fy) * cube_.tag_size_mm / predicted.translation().z();
  r.decimate = std::clamp(std::floor(tag_px / settings_.roi_tag_px), 1.0, 8.0);
  return r;
}

double CubeTracker::locating_decimation() const {
  if (!settings_.roi || coarse_search_missed_) return settings_.decimate;
  // As many pixels searched as in a 640x480 frame at `decimate` (whole
  // steps): the search costs about the same, and with a lens of the same
  // field of view a tag is about as many decimated pixels across.
  const double scale = std::sqrt(static_cast<double>(camera_.width) * camera_.height /
                                 (kLocatingReferenceWidth * kLocatingReferenceHeight));
  return std::max(settings_.decimate, std::floor(settings_.decimate * scale));
}

std::optional<TrackedPose> CubeTracker::track(const GrayImage& image, double t) {
  if (image.width != camera_.width || image.height != camera_.height) {
    throw std::invalid_argument("frame is " + std::to_string(image.width) + "x" +
                                std::to_string(image.height) + " but the camera model is " +
                                std::to_string(camera_.width) + "x" +
                                std::to_string(camera_.height));
  }
  const auto start = std::chrono::steady_clock::now();
  ++stats_.frames;
  const bool have_previous = previous_ && std::abs(t - previous_t_) <= kPreviousMaxAge;
  // What the detections are matched against: the pose predicted for t
  // (motion prior) or the last pose. It only chooses between the
  // measurement's own solutions and seeds the solve; the pose is the
  // minimum of the corners' reprojection error alone.
  std::optional<Eigen::Isometry3d> prior;
  if (have_previous) prior = settings_.motion_prior ? predict_pose(t) : *previous_;
  const Eigen::Isometry3d* previous = prior ? &*prior : nullptr;

  double detect_s = 0.0;
  auto attempt = [&](const std::optional<Region>& r) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<TagObservation> seen =
        r ? detector_.detect_region(image, r->x, r->y, r->w, r->h, r->decimate)
          : detector_.detect(image);
    const double d = r ? r->decimate : settings_.decimate;
    stats_.searched_pixels +=
        (r ? static_cast<double>(r->w) * r->h : static_cast<double>(image.width) * image.height) /
        (d * d);
    detect_s += seconds_since(t0);
    return solve(seen, image, previous);
  };
  std::optional<Region> region;
  if (settings_.roi && have_previous) region = predict_region(t);
  // The periodic whole-frame search, at the region's decimation (the
  // tags' size is known from the pose) but never finer than `decimate`:
  // a far cube's fine region decimation over the whole frame would cost
  // several frame periods. When it gives no pose, the region follows, and
  // when that gives none, the whole frame at the locating decimation
  // unless done.
  Attempt a;
  const double locate = locating_decimation();
  bool located = false;  // the whole frame was searched at `locate` or finer
  const bool periodic = region && frames_since_full_ + 1 >= settings_.roi_full_frame_every;
  if (periodic) {
    const double d = std::max(region->decimate, settings_.decimate);
    a = attempt(Region{0, 0, image.width, image.height, d});
    located = d <= locate;
    frames_since_full_ = 0;
  }
  bool from_region = false;
  if (region && (!periodic || a.result != Attempt::Result::pose)) {
    a = attempt(region);
    from_region = a.result == Attempt::Result::pose;
    if (from_region) {
      ++frames_since_full_;
    } else {
      ++stats_.roi_fallbacks;
    }
  }
  if (a.result != Attempt::Result::pose && !located) {
    a = attempt(locate == settings_.decimate
                    ? std::nullopt
                    : std::optional<Region>(Region{0, 0, image.width, image.height, locate}));
    coarse_search_missed_ = locate != settings_.decimate && a.result != Attempt::Result::pose;
    frames_since_full_ = 0;
    // Found coarser than the region would search it: the corners of a
    // coarse search are fewer and rougher, so the region around that pose
    // gives this frame's pose when it finds one.
    if (a.result == Attempt::Result::pose && locate > settings_.decimate) {
      const Eigen::Isometry3d found = a.pose;
      const std::optional<Region> around = region_between(found, found);
      if (around && around->decimate < locate) {
        previous = &found;
        Attempt fine = attempt(around);
        if (fine.result == Attempt::Result::pose) a = fine;
      }
    }
  }
  ++(from_region ? stats_.roi_frames : stats_.full_frames);
  stats_.foreign_tags += a.foreign;
  const double total_s = seconds_since(start);
  stats_.detect_seconds += detect_s;
  stats_.pose_seconds += total_s - detect_s;
  stats_.total_seconds += total_s;

  switch (a.result) {
    case Attempt::Result::no_tags: return reject(t, stats_.frames_without_tags);
    case Attempt::Result::ambiguous: return reject(t, stats_.rejected_ambiguous);
    case Attempt::Result::reprojection: return reject(t, stats_.rejected_reprojection);
    case Attempt::Result::pose: break;
  }
  return accept(a.pose, a.err, a.tags, t);
}

TrackedPose CubeTracker::accept(const Eigen::Isometry3d& camera_from_cube, double err, int tags,
                                double t) {
  before_previous_ = previous_;
  before_previous_t_ = previous_t_;
  previous_ = camera_from_cube;
  previous_t_ = t;
  end_gap();

  TrackedPose out;
  Eigen::Isometry3d pose = camera_from_cube;
  if (camera_.world_from_camera) pose = *camera_.world_from_camera * camera_from_cube;
  out.sample.t = t;
  out.sample.p = pose.translation();
  out.sample.q = Eigen::Quaterniond(pose.linear()).normalized();
  if (out.sample.q.dot(last_q_) < 0.0) out.sample.q.coeffs() *= -1.0;  // continuous sign
  last_q_ = out.sample.q;
  out.tags_used = tags;
  out.reprojection_error_px = err;
  ++stats_.poses;
  stats_.last_reprojection_px = err;
  reprojection_sum_ += err;
  stats_.mean_reprojection_px = reprojection_sum_ / static_cast<double>(stats_.poses);
  stats_.max_reprojection_px = std::max(stats_.max_reprojection_px, err);
  return out;
}

}  // namespace wandrec::tracker
