// SPDX-License-Identifier: MIT
#pragma once
// Step 1 (B) of method.md: least-squares smoothing over user sections.
//
// Each coordinate in a section is a polynomial of the section's degree in
// time mapped to x in [-1, 1], written in the Legendre basis and fitted by
// Householder QR (never the normal equations), so degree 20 and beyond stays
// accurate. Velocity is the analytic derivative. Samples outside every
// section keep their positions and get eq. 1 velocities.
//
// Sections that touch (one's end equals the next one's start) form a chain
// fitted as one problem with equality constraints at each joint: value and
// derivatives up to order k = min(joint_continuity, min(degree) - 1) agree,
// so a joint never makes a jump or a velocity kink. Each section is first
// reduced by its own QR to a small triangular system; the chain is then the
// sparse augmented (KKT) system [I R 0; R' 0 C'; 0 C 0] solved by sparse LU,
// linear in the number of sections. Overlapping sections are an error.
//
// Orientation (when enabled) is fitted in the same sections, each cut into
// pieces with a local chart and blended across joints, so any number of
// turns is smoothed correctly (orientation_smoothing.hpp).
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "pipeline/params.hpp"
#include "pipeline/sample.hpp"

namespace wandrec::pipeline {

struct SmoothingOptions {
  int joint_continuity = 2;
  bool orientation = true;
};

// What happened in one section (in time order).
struct SectionFit {
  Section section;               // as used: clipped to the data's time span
  std::size_t first = 0;         // first sample index fitted by this section
  std::size_t count = 0;         // number of samples fitted
  int joined_to_next = -1;       // continuity order of the joint to the next section, -1 = none
  double rms_residual_mm = 0.0;  // RMS distance between input and fit in this section
  std::size_t orientation_unsmoothed = 0;  // samples whose orientation turned too fast to smooth
};

// Smooths `s` in place (positions, orientations, velocities). Section times
// are in the samples' own time base. Throws std::invalid_argument for
// overlapping sections or a section with fewer than degree+1 samples, and
// std::runtime_error if a system is singular.
std::vector<SectionFit> smooth(Samples& s, const std::vector<Section>& sections,
                               const SmoothingOptions& opt = {});

// The median time step between neighbouring samples; needs >= 2 samples.
double median_period(const Samples& s);

// Joined sections of about `length` seconds covering the samples' time
// span, each holding at least degree+1 samples (short ones are merged).
// A gap between samples longer than kGapPeriods median sample periods ends
// one chain and starts the next at the samples on its two sides: no section
// spans it (a run too short for the degree gets none and stays unsmoothed).
std::vector<Section> auto_sections(const Samples& s, double length, int degree);
inline constexpr double kGapPeriods = 10.0;

// The section length chosen for `s` by generalised cross-validation: of a
// geometric series of candidate lengths (from 8 sample periods to the whole
// take), the one whose joined fit of `degree` (auto_sections, C^k joints)
// minimises GCV = n RSS / (n - p)^2, where RSS is the squared distance
// between samples and fit and p the fit's free coefficients per coordinate
// (each section's degree + 1, less k + 1 per C^k joint). GCV estimates the error
// of the fit against the unseen true path without knowing the noise, so
// the length balances noise left in (too short) against motion smoothed
// away (too long). GCV falls to one minimum and then rises: every other
// length is fitted until two rises in a row past the lowest score, then
// the two beside it (`candidates` counts the lengths fitted; of equal
// scores the shorter length). A take of more than 4800 samples is judged on four
// windows of 1200 samples spread over it (candidates up to a window's
// span). Positions only; `s` is not changed. Returns a length of 0 when the
// take is too short for two candidates.
struct SectionLengthChoice {
  double length_s = 0.0;
  double gcv_mm2 = 0.0;  // the score of that length
  int candidates = 0;    // lengths tried
};
SectionLengthChoice choose_section_length(const Samples& s, int degree, int joint_continuity);
// The same with each candidate fitted by `fit`: it smooths a window of `s`
// (a copy of the samples from index `first` on) in place with sections of
// about `length` and returns its fits, whose degrees and joints count the
// free coefficients (discontinuities.hpp fits in pieces between breaks).
using WindowFit =
    std::function<std::vector<SectionFit>(Samples& window, std::size_t first, double length)>;
SectionLengthChoice choose_section_length(const Samples& s, int degree, const WindowFit& fit);

// Legendre polynomials P_0..P_degree and their `order`-th derivative with
// respect to x at x (out has degree+1 entries; degree 0..kMaxDegree).
void legendre_basis(double x, int degree, int order, double* out);

// The least-squares fit min |A c - B| with A(r, k) = P_k(x_r) (x in [-1, 1],
// B one row of three values per x) reduced to R c = y, R upper triangular
// with R^T R = A^T A. Not full rank when the samples are too clustered
// for the degree.
struct LegendreFit {
  Eigen::MatrixXd R;  // (degree+1)x(degree+1)
  Eigen::MatrixXd y;  // (degree+1)x3
  bool full_rank = true;
};
LegendreFit reduce_legendre(std::span<const double> x, const Eigen::MatrixX3d& B, int degree);

}  // namespace wandrec::pipeline
