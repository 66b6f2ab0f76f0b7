// SPDX-License-Identifier: MIT
#pragma once
// Velocity breaks: bounces, corners and stop-and-go, found on the raw
// (outlier-free, unsmoothed) samples, and the smoothing and keyframes that
// keep them.
//
// Jumps (bounce, corner at speed). At each sample i a window of up to
// kBreakWindow samples on each side is fitted, per coordinate, by least
// squares with a continuous piecewise quadratic whose velocity may jump at
// t_i:  p(x) = a0 + a1 x + a2 x^2 + c x+ + d x+^2,  x = (t - t_i) / h,
// x+ = max(x, 0). c / h is the velocity jump and its standard error follows
// from the noise sigma (estimate_noise_mm, noise.hpp). A sample is a candidate when the
// jump is both significant (|c| > break_sigma standard errors) and large
// (|c / h| > break_jump_mm_s); of a run of candidates the one whose model
// fits best (least residual) is the break. Smooth motion passes: a cubic
// term changes the two one-sided slopes alike, so it makes no jump, and a
// quartic one only O(h^3) of one.
//
// Stop-and-go. The speed at each sample is the slope of a plain quadratic
// fitted over the same window. A run of samples slower than
// max(break_stop_mm_s, 3 sqrt 3 x its standard error) lasting at least
// break_stop_s is a rest: its first sample is a Stop break and its last a
// Go break (unless it touches the take's end).
//
// Samples are cut into pieces at the breaks; neighbouring pieces share the
// break sample. Each piece is smoothed on its own (the sections clipped to
// it), so no smoothing section straddles a break, and gets its own
// keyframes; the break sample becomes a Break keyframe with split tangents:
// the incoming velocity of the piece before, the outgoing one of the piece
// after.
#include <string>
#include <vector>

#include "pipeline/params.hpp"
#include "pipeline/sample.hpp"
#include "pipeline/smoothing.hpp"

namespace wandrec::pipeline {

// Samples on each side of a candidate in the jump and speed fits.
inline constexpr std::size_t kBreakWindow = 8;

enum class BreakKind { Jump, Stop, Go };

const char* to_string(BreakKind k);

struct Break {
  std::size_t index = 0;  // sample index
  double t = 0.0;         // its time
  BreakKind kind = BreakKind::Jump;
  double score = 0.0;                               // Jump: |jump| in standard errors; else 0
  Eigen::Vector3d jump = Eigen::Vector3d::Zero();   // estimated velocity change, mm/s
  Eigen::Vector3d v_in = Eigen::Vector3d::Zero();   // arriving velocity after smoothing, mm/s
  Eigen::Vector3d v_out = Eigen::Vector3d::Zero();  // leaving velocity after smoothing, mm/s
};

// Breaks in `s` (times strictly increasing), sorted by index, never at the
// first or last sample (a Jump not within 2 of them), at least 4 samples
// apart. Uses p.break_sigma,
// break_jump_mm_s, break_stop_mm_s and break_stop_s (not p.breaks), and the
// noise of `s` as estimate_noise_mm(s) gives it (the first form estimates it).
std::vector<Break> detect_breaks(const Samples& s, const Params& p);
std::vector<Break> detect_breaks(const Samples& s, const Params& p, double noise_mm);

// smooth() on each piece between breaks with `sections` (or, when empty and
// section_length_s > 0, automatic sections of each piece) clipped to it; a
// section left with too few samples for its degree gets the highest degree
// they support (a warning says so). A Stop or Go sample is shared by its
// two pieces and gets the mean of its two fitted positions. A Jump sample
// lies on one of the two branches, not known which, so neither piece fits
// it: a quadratic over up to kBreakWindow smoothed samples of each side,
// carried to its time, gives the arriving and the leaving velocity, and its
// position is the nearer side's value. The break's v_in and v_out are
// filled, the sample keeps the outgoing velocity. Returns the fits with
// indices into `s`.
std::vector<SectionFit> smooth_between_breaks(Samples& s, std::vector<Break>& breaks,
                                              const std::vector<Section>& sections,
                                              double section_length_s, int section_degree,
                                              const SmoothingOptions& opt,
                                              std::vector<std::string>& warnings);

// choose_section_length with every candidate smoothed as
// smooth_between_breaks smooths it (orientation aside): in pieces between
// the breaks that lie inside a window, so that a bounce or a corner does
// not pass for motion too fast for long sections.
SectionLengthChoice choose_section_length(const Samples& s, const std::vector<Break>& breaks,
                                          int degree, int joint_continuity);

// extract_keyframes on each piece (its last sample arriving with the
// break's v_in); each break sample becomes one Break keyframe with v_in.
Keyframes keyframes_between_breaks(const Samples& s, const std::vector<Break>& breaks,
                                   const Params& p);

}  // namespace wandrec::pipeline
