// SPDX-License-Identifier: MIT
// Fuzz target: the readers of `wandrec inspect` (emit/reader.hpp) on
// untrusted files. The first byte picks the format (its value mod 5:
// mrs, json, gltf, glb, bvh), the rest is the file. Any input is a Motion
// or an InputError naming the file; never another exception, a crash or a
// hang. A Motion it accepts has a finite span and at least one pose, and
// evaluates, in either recording frame, to finite positions inside its
// bounds and unit quaternions, before, inside and after the span.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "emit/reader.hpp"
#include "tests/fuzz/fuzz_check.hpp"

using namespace wandrec;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const emit::MotionFormat kFormats[5] = {emit::MotionFormat::Mrs, emit::MotionFormat::Json,
                                                 emit::MotionFormat::Gltf, emit::MotionFormat::Glb,
                                                 emit::MotionFormat::Bvh};
  const emit::MotionFormat format = kFormats[data[0] % 5];
  const std::string_view bytes(reinterpret_cast<const char*>(data + 1), size - 1);
  emit::Motion m;
  try {
    m = emit::read_motion(bytes, format, "fuzz");
  } catch (const InputError& e) {
    FUZZ_CHECK(e.file() == "fuzz" && !e.message().empty());
    return 0;
  }
  FUZZ_CHECK(m.count >= 1);
  FUZZ_CHECK(std::isfinite(m.t_first) && std::isfinite(m.t_last) && m.t_first <= m.t_last);
  for (emit::Frame frame : {emit::Frame::Camera, emit::Frame::World}) {
    const Eigen::AlignedBox3d box = emit::position_bounds(m, frame);
    FUZZ_CHECK(box.min().allFinite() && box.max().allFinite());
    const double slack = 1e-6 * (1.0 + box.min().norm() + box.max().norm());
    for (int i = -1; i <= 9; ++i) {
      const double a = i / 8.0, t = m.t_first * (1 - a) + m.t_last * a;
      const emit::MotionPose p = emit::pose_at(m, t, frame);
      FUZZ_CHECK(p.position_mm.allFinite());
      FUZZ_CHECK(std::abs(p.orientation.norm() - 1.0) < 1e-6 && p.orientation.w() >= 0.0);
      FUZZ_CHECK((p.position_mm.array() >= box.min().array() - slack).all());
      FUZZ_CHECK((p.position_mm.array() <= box.max().array() + slack).all());
    }
  }
  return 0;
}
