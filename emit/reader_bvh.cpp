// SPDX-License-Identifier: MIT
// read_bvh: a Biovision Hierarchy file as the pose of its root joint. The
// hierarchy may hold child joints (their channels are read past); the
// root's position channels (plus its OFFSET) and rotation channels, in the
// order listed (R = R1 R2 R3), give one frame per line, frame i at
// i * Frame Time. Units are BVH's own: docs/emitters.md fixes metres and
// +Y up for wandrec's files.
#include <charconv>
#include <cmath>
#include <numbers>

#include "emit/reader_detail.hpp"

namespace wandrec::emit::detail {

namespace {

constexpr std::size_t kMaxJoints = 1000;
constexpr std::size_t kMaxDepth = 64;

struct Word {
  std::string_view text;
  std::size_t line = 0, col = 0;
};

class BvhReader {
 public:
  BvhReader(std::string_view text, std::string file) : text_(text), file_(std::move(file)) {}
  Motion run();

 private:
  [[noreturn]] void fail(std::size_t line, std::size_t col, const std::string& msg) const {
    throw InputError(file_, line, col, msg);
  }
  [[noreturn]] void fail(const Word& w, const std::string& msg) const { fail(w.line, w.col, msg); }

  // The next word of the hierarchy; text empty at the end.
  Word next();
  Word expect(std::string_view want);
  double number(const Word& w, const char* what) const;
  void joint_body(bool root);

  std::string_view text_;
  std::string file_;
  std::size_t pos_ = 0, line_ = 1, line_start_ = 0;
  std::size_t depth_ = 0, joints_ = 0, channels_ = 0;
  // Root channels: column in the frame line of x, y, z position (-1 none)
  // and of each rotation with its axis.
  int pos_col_[3] = {-1, -1, -1};
  std::vector<std::pair<int, int>> rot_cols_;  // (column, axis 0..2)
  Eigen::Vector3d root_offset_ = Eigen::Vector3d::Zero();
  std::string root_name_;
};

Word BvhReader::next() {
  while (pos_ < text_.size()) {
    const char c = text_[pos_];
    if (c == '\n') {
      ++line_;
      line_start_ = ++pos_;
    } else if (c == ' ' || c == '\t' || c == '\r') {
      ++pos_;
    } else {
      break;
    }
  }
  Word w;
  w.line = line_;
  w.col = pos_ - line_start_ + 1;
  const std::size_t start = pos_;
  while (pos_ < text_.size() && text_[pos_] != ' ' && text_[pos_] != '\t' && text_[pos_] != '\r' &&
         text_[pos_] != '\n') {
    const auto u = static_cast<unsigned char>(text_[pos_]);
    if (u < 0x20 || u == 0x7f)
      fail(line_, pos_ - line_start_ + 1, "control character (byte " + std::to_string(u) + ")");
    ++pos_;
  }
  w.text = text_.substr(start, pos_ - start);
  return w;
}

Word BvhReader::expect(std::string_view want) {
  const Word w = next();
  if (w.text != want) {
    fail(w, "expected '" + std::string(want) + "', got " +
                (w.text.empty() ? std::string("the end of the file")
                                : "'" + std::string(w.text) + "'"));
  }
  return w;
}

double BvhReader::number(const Word& w, const char* what) const {
  double v = 0.0;
  const char* b = w.text.data();
  const char* e = b + w.text.size();
  auto [ptr, ec] = std::from_chars(b, e, v);
  if (w.text.empty() || ec != std::errc() || ptr != e || !std::isfinite(v))
    fail(w, std::string("expected ") + what + ", got '" + std::string(w.text) + "'");
  if (std::abs(v) > kMaxMotionValue) fail(w, std::string(what) + " is beyond +-1e12");
  return v;
}

// From after a joint's name: "{ OFFSET x y z CHANNELS n ... (JOINT | End Site)* }".
void BvhReader::joint_body(bool root) {
  if (++depth_ > kMaxDepth) fail(line_, pos_ - line_start_ + 1, "joints nested deeper than 64");
  if (++joints_ > kMaxJoints) fail(line_, pos_ - line_start_ + 1, "more than 1000 joints");
  expect("{");
  expect("OFFSET");
  Eigen::Vector3d off;
  for (int c = 0; c < 3; ++c) off[c] = number(next(), "an OFFSET coordinate");
  if (root) root_offset_ = off;
  expect("CHANNELS");
  const Word nw = next();
  const double n = number(nw, "the channel count");
  if (n != std::floor(n) || n < 0 || n > 6) fail(nw, "channel count must be 0..6");
  for (int i = 0; i < static_cast<int>(n); ++i) {
    const Word ch = next();
    const std::string_view t = ch.text;
    int axis = -1;
    if (!t.empty() && (t[0] == 'X' || t[0] == 'Y' || t[0] == 'Z')) axis = t[0] - 'X';
    const std::string_view kind = t.empty() ? t : t.substr(1);
    if (axis < 0 || (kind != "position" && kind != "rotation"))
      fail(ch, "unknown channel '" + std::string(t) + "' (Xposition .. Zrotation)");
    if (root) {
      const int col = static_cast<int>(channels_);
      if (kind == "position") {
        if (pos_col_[axis] >= 0) fail(ch, "channel '" + std::string(t) + "' given twice");
        pos_col_[axis] = col;
      } else {
        rot_cols_.emplace_back(col, axis);
      }
    }
    ++channels_;
  }
  while (true) {
    const Word w = next();
    if (w.text == "}") break;
    if (w.text == "JOINT") {
      const Word name = next();
      if (name.text.empty()) fail(name, "expected the joint's name");
      joint_body(false);
    } else if (w.text == "End") {
      expect("Site");
      expect("{");
      expect("OFFSET");
      for (int c = 0; c < 3; ++c) number(next(), "an OFFSET coordinate");
      expect("}");
    } else {
      fail(w, "expected 'JOINT', 'End Site' or '}', got " +
                  (w.text.empty() ? std::string("the end of the file")
                                  : "'" + std::string(w.text) + "'"));
    }
  }
  --depth_;
}

Eigen::Quaterniond axis_rotation(int axis, double deg) {
  return Eigen::Quaterniond(
      Eigen::AngleAxisd(deg * std::numbers::pi / 180.0, Eigen::Vector3d::Unit(axis)));
}

Motion BvhReader::run() {
  expect("HIERARCHY");
  expect("ROOT");
  const Word name = next();
  if (name.text.empty()) fail(name, "expected the root joint's name");
  root_name_ = std::string(name.text);
  joint_body(true);
  expect("MOTION");
  expect("Frames:");
  const Word fw = next();
  const double frames = number(fw, "the frame count");
  if (frames != std::floor(frames) || frames < 1 || frames > static_cast<double>(kMaxMotionSamples))
    fail(fw, "frame count must be 1.." + std::to_string(kMaxMotionSamples));
  expect("Frame");
  expect("Time:");
  const Word tw = next();
  const double dt = number(tw, "the frame time (s)");
  if (!(dt > 0.0) || !std::isfinite(dt * (frames - 1)))
    fail(tw, "frame time must be > 0 and the span finite");
  // The rest of the Frame Time line must be empty.
  while (pos_ < text_.size() && text_[pos_] != '\n') {
    if (text_[pos_] != ' ' && text_[pos_] != '\t' && text_[pos_] != '\r')
      fail(line_, pos_ - line_start_ + 1, "unexpected text after the frame time");
    ++pos_;
  }

  Motion m;
  m.file = file_;
  m.format = MotionFormat::Bvh;
  m.name = root_name_;
  m.yup = true;
  m.axes = "+Y up, right-handed (wandrec's BVH, docs/emitters.md)";
  m.units = "metres, degrees, seconds";
  m.sampled = true;
  SampledTrack tr, rr;
  const auto n = static_cast<std::size_t>(frames);
  std::vector<double> vals(channels_);
  for (std::size_t f = 0; f < n; ++f) {
    if (pos_ + 1 >= text_.size())
      fail(line_ + 1, 1,
           "the file ends after " + std::to_string(f) + " of " + std::to_string(n) + " frames");
    ++pos_;  // the '\n'
    ++line_;
    line_start_ = pos_;
    const std::size_t frame_line = line_;
    for (std::size_t c = 0; c < channels_; ++c) {
      const Word w = next();
      if (w.line != frame_line || w.text.empty())
        fail(frame_line, 0,
             "frame " + std::to_string(f) + " has " + std::to_string(c) + " values, expected " +
                 std::to_string(channels_));
      vals[c] = number(w, "a channel value");
    }
    // Nothing else on the line.
    while (pos_ < text_.size() && text_[pos_] != '\n') {
      if (text_[pos_] != ' ' && text_[pos_] != '\t' && text_[pos_] != '\r')
        fail(line_, pos_ - line_start_ + 1,
             "frame " + std::to_string(f) + " has more than " + std::to_string(channels_) +
                 " values");
      ++pos_;
    }
    Eigen::Vector3d p = root_offset_;
    for (int a = 0; a < 3; ++a) {
      if (pos_col_[a] >= 0) p[a] += vals[static_cast<std::size_t>(pos_col_[a])];
    }
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    for (const auto& [col, axis] : rot_cols_)
      q = q * axis_rotation(axis, vals[static_cast<std::size_t>(col)]);
    const double t = static_cast<double>(f) * dt;
    tr.times.push_back(t);
    rr.times.push_back(t);
    tr.vectors.push_back(p);
    rr.quats.push_back(q.normalized());
  }
  // Only blank lines may follow.
  while (pos_ < text_.size()) {
    const char c = text_[pos_];
    if (c == '\n') {
      ++line_;
      line_start_ = pos_ + 1;
    } else if (c != ' ' && c != '\t' && c != '\r') {
      fail(line_, pos_ - line_start_ + 1,
           "text after the " + std::to_string(n) + " frames the file declares");
    }
    ++pos_;
  }
  m.interpolation = "frames (position lerp, rotation slerp between them)";
  m.count = n;
  m.t_first = 0.0;
  m.t_last = tr.times.back();
  m.translation = std::move(tr);
  m.rotation = std::move(rr);
  return m;
}

}  // namespace

Motion read_bvh(std::string_view text, const std::string& file) {
  return BvhReader(text, file).run();
}

}  // namespace wandrec::emit::detail
