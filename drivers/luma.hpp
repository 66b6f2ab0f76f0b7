// SPDX-License-Identifier: MIT
#pragma once
// Luma: every capture format to the tracker's input, an 8-bit grey frame
// (PixelFormat::Gray8). The one pixel conversion of wandrec; back ends call
// it on the capture thread, consumers may call it on frames of any source.
//   Gray8  returned as is (same pixels, same keepalive; no copy).
//   Nv12   the first plane is luma: a view of it (no copy, same keepalive).
//          Planar YUV 4:2:0 (I420) frames, whose first plane is luma too,
//          come as Nv12.
//   Yuyv   luma is every other byte: copied into a pooled buffer.
//   Rgb24  R,G,B bytes weighted 77/150/29 (BT.601, 8-bit fixed point) into a
//   Bgr24  pooled buffer (Bgr24: the same with the bytes stored B,G,R).
//   Mjpeg  decoded by libjpeg(-turbo) straight to grayscale (only the Y
//          component) into a pooled buffer; tables a UVC camera leaves out
//          are the standard ones. libjpeg warnings count as errors: a damaged
//          frame is not tracked.
// A converted frame's keepalive is the pooled buffer: when its last holder
// lets go the buffer returns to `pool`. Width, height, timestamp and
// sequence are kept; a converted frame's stride is its width.
//
// Throws std::invalid_argument naming the format and the problem: a width,
// height or stride that does not fit the data, a JPEG that does not decode
// or claims a side over kMaxJpegSide. Thread-safe (the pool is).
#include "drivers/buffer_pool.hpp"
#include "drivers/frame.hpp"

namespace wandrec::drivers {

Frame to_luma(const Frame& frame, BufferPool& pool);

// Largest accepted JPEG side, against garbage headers claiming huge images.
inline constexpr int kMaxJpegSide = 8192;

}  // namespace wandrec::drivers
