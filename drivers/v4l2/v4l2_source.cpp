// SPDX-License-Identifier: MIT
#include "drivers/v4l2/v4l2_source.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <vector>

#include "drivers/clock.hpp"
#include "drivers/luma.hpp"

namespace wandrec::drivers {
namespace {

int xioctl(int fd, unsigned long request, void* arg) {
  int r;
  do {
    r = ::ioctl(fd, request, arg);
  } while (r < 0 && errno == EINTR);
  return r;
}

[[noreturn]] void fail(const std::string& path, const std::string& what, int e = errno) {
  throw V4l2Error(path + ": " + what + (e ? std::string(": ") + std::strerror(e) : ""), e);
}

bool device_lost(int e) {
  return e == ENODEV || e == EIO || e == ENXIO || e == EBADF;
}

}  // namespace

// One open device: fd, mmap buffers, streaming state. Shared by the capture
// thread and the keepalives of zero-copy frames, so buffers stay mapped
// until the last frame is released; the destructor unmaps and closes.
struct V4l2FrameSource::Device {
  struct Buffer {
    void* start = MAP_FAILED;
    std::size_t length = 0;
  };
  std::string path;
  int fd = -1;
  std::vector<Buffer> buffers;
  V4l2Negotiated neg;
  std::mutex mutex;  // guards streaming and QBUF from keepalive deleters
  bool streaming = false;

  ~Device() {
    if (fd >= 0 && streaming) {
      v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      xioctl(fd, VIDIOC_STREAMOFF, &type);
    }
    for (auto& b : buffers) {
      if (b.start != MAP_FAILED) ::munmap(b.start, b.length);
    }
    if (fd >= 0) ::close(fd);
  }

  bool queue(unsigned index) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = index;
    return xioctl(fd, VIDIOC_QBUF, &b) == 0;
  }

  // Called when the last keepalive of a zero-copy frame goes away.
  void requeue(unsigned index) {
    std::lock_guard lock(mutex);
    if (streaming) queue(index);
  }

  void stream_off() {
    std::lock_guard lock(mutex);
    if (!streaming) return;
    v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    xioctl(fd, VIDIOC_STREAMOFF, &type);
    streaming = false;
  }
};

// Per-stream state of the capture thread, from one open to its failure.
struct V4l2FrameSource::Stream {
  std::shared_ptr<Device> dev;
  std::int64_t last_frame_ns = 0;  // dequeue time of the last buffer
  bool have_seq = false;
  std::uint32_t last_seq = 0;
  bool warned_stamps = false;
};

namespace {

void set_control(int fd, const std::string& path, std::uint32_t id, const char* name, int value) {
  v4l2_queryctrl q{};
  q.id = id;
  if (xioctl(fd, VIDIOC_QUERYCTRL, &q) < 0 || (q.flags & V4L2_CTRL_FLAG_DISABLED)) {
    spdlog::warn("v4l2: {}: control {} not supported; left as is", path, name);
    return;
  }
  const int v = std::clamp(value, q.minimum, q.maximum);
  if (v != value) spdlog::warn("v4l2: {}: {} {} clamped to {}", path, name, value, v);
  v4l2_control c{id, v};
  if (xioctl(fd, VIDIOC_S_CTRL, &c) < 0) {
    spdlog::warn("v4l2: {}: setting {} = {}: {}", path, name, v, std::strerror(errno));
  } else {
    spdlog::info("v4l2: {}: {} = {}", path, name, v);
  }
}

// The steps of opening a device, in order. Each throws V4l2Error naming the
// device and what it refused.

void open_fd(V4l2FrameSource::Device& dev) {
  dev.fd = ::open(dev.path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (dev.fd < 0) fail(dev.path, "cannot open");
}

// A single-planar streaming capture device; records driver and card.
void check_capabilities(V4l2FrameSource::Device& dev) {
  v4l2_capability cap{};
  if (xioctl(dev.fd, VIDIOC_QUERYCAP, &cap) < 0) {
    fail(dev.path, "not a V4L2 device (VIDIOC_QUERYCAP)");
  }
  const std::uint32_t caps =
      (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE)) {
    fail(dev.path,
         (caps & V4L2_CAP_VIDEO_CAPTURE_MPLANE)
             ? "multi-planar capture only; this driver needs a single-planar device"
             : "not a video capture device",
         0);
  }
  if (!(caps & V4L2_CAP_STREAMING)) fail(dev.path, "no streaming I/O", 0);
  dev.neg.driver = reinterpret_cast<const char*>(cap.driver);
  dev.neg.card = reinterpret_cast<const char*>(cap.card);
}

void check_format_offered(const V4l2FrameSource::Device& dev, std::uint32_t want) {
  std::string offered;
  bool found = false;
  v4l2_fmtdesc d{};
  d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  for (; xioctl(dev.fd, VIDIOC_ENUM_FMT, &d) == 0; ++d.index) {
    offered += (offered.empty() ? "" : " ") + fourcc_to_string(d.pixelformat);
    found = found || d.pixelformat == want;
  }
  if (!found) {
    fail(dev.path,
         "pixel format " + fourcc_to_string(want) +
             " not offered (device offers: " + (offered.empty() ? "none" : offered) + ")",
         0);
  }
}

// Sets format and size; the driver must keep both.
void set_format(V4l2FrameSource::Device& dev, const V4l2Options& o) {
  const std::uint32_t want = fourcc_of(o.format);
  check_format_offered(dev, want);
  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  fmt.fmt.pix.width = static_cast<std::uint32_t>(o.width);
  fmt.fmt.pix.height = static_cast<std::uint32_t>(o.height);
  fmt.fmt.pix.pixelformat = want;
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  if (xioctl(dev.fd, VIDIOC_S_FMT, &fmt) < 0) fail(dev.path, "VIDIOC_S_FMT");
  if (fmt.fmt.pix.pixelformat != want) {
    fail(dev.path, "driver switched the format to " + fourcc_to_string(fmt.fmt.pix.pixelformat), 0);
  }
  dev.neg.format = o.format;
  dev.neg.width = static_cast<int>(fmt.fmt.pix.width);
  dev.neg.height = static_cast<int>(fmt.fmt.pix.height);
  dev.neg.bytesperline = static_cast<int>(fmt.fmt.pix.bytesperline);
  dev.neg.sizeimage = fmt.fmt.pix.sizeimage;
  // The camera model is calibrated for one size: another one is an error
  // here, not a tracker that rejects every frame later.
  if (dev.neg.width != o.width || dev.neg.height != o.height) {
    fail(dev.path,
         "asked " + std::to_string(o.width) + "x" + std::to_string(o.height) +
             ", the driver offers " + std::to_string(dev.neg.width) + "x" +
             std::to_string(dev.neg.height) +
             " instead: set camera.v4l2.width/height to a size the camera delivers (with a "
             "camera model calibrated for it)",
         0);
  }
  if (dev.neg.bytesperline == 0) {  // some drivers leave it 0 for packed formats
    dev.neg.bytesperline = dev.neg.width * (o.format == PixelFormat::Yuyv ? 2 : 1);
  }
}

// Asks for o.fps when the driver lets us, then records the rate in effect.
void set_frame_rate(V4l2FrameSource::Device& dev, const V4l2Options& o) {
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (o.fps > 0 && xioctl(dev.fd, VIDIOC_G_PARM, &parm) == 0 &&
      (parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
    parm.parm.capture.timeperframe = {1, static_cast<std::uint32_t>(o.fps)};
    if (xioctl(dev.fd, VIDIOC_S_PARM, &parm) < 0) {
      spdlog::warn("v4l2: {}: cannot set {} fps: {}", dev.path, o.fps, std::strerror(errno));
    }
  } else if (o.fps > 0) {
    spdlog::warn("v4l2: {}: frame rate not settable; using the driver's", dev.path);
  }
  parm = {};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(dev.fd, VIDIOC_G_PARM, &parm) == 0 && parm.parm.capture.timeperframe.numerator > 0) {
    dev.neg.fps = static_cast<double>(parm.parm.capture.timeperframe.denominator) /
                  parm.parm.capture.timeperframe.numerator;
  }
}

// Manual exposure and gain when configured; unsupported controls are logged.
void set_exposure_and_gain(const V4l2FrameSource::Device& dev, const V4l2Options& o) {
  if (o.exposure_us) {
    set_control(dev.fd, dev.path, V4L2_CID_EXPOSURE_AUTO, "exposure_auto (manual)",
                V4L2_EXPOSURE_MANUAL);
    set_control(dev.fd, dev.path, V4L2_CID_EXPOSURE_ABSOLUTE, "exposure_absolute (100 us)",
                std::max(1, *o.exposure_us / 100));
  }
  if (o.gain) {
    set_control(dev.fd, dev.path, V4L2_CID_AUTOGAIN, "autogain (off)", 0);
    set_control(dev.fd, dev.path, V4L2_CID_GAIN, "gain", *o.gain);
  }
}

// Requests and maps the mmap buffers; notes whether their stamps are monotonic.
void map_buffers(V4l2FrameSource::Device& dev, const V4l2Options& o) {
  v4l2_requestbuffers req{};
  req.count = static_cast<std::uint32_t>(o.buffer_count());
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (xioctl(dev.fd, VIDIOC_REQBUFS, &req) < 0) fail(dev.path, "VIDIOC_REQBUFS (mmap)");
  if (req.count < 2) fail(dev.path, "driver granted " + std::to_string(req.count) + " buffers", 0);
  dev.buffers.resize(req.count);
  for (unsigned i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (xioctl(dev.fd, VIDIOC_QUERYBUF, &b) < 0) fail(dev.path, "VIDIOC_QUERYBUF");
    void* p = ::mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, dev.fd, b.m.offset);
    if (p == MAP_FAILED) fail(dev.path, "mmap");
    dev.buffers[i] = {p, b.length};
    if (i == 0) {
      dev.neg.monotonic_timestamps =
          (b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
    }
  }
  dev.neg.buffers = static_cast<int>(req.count);
}

void start_streaming(V4l2FrameSource::Device& dev) {
  for (unsigned i = 0; i < dev.buffers.size(); ++i) {
    if (!dev.queue(i)) fail(dev.path, "VIDIOC_QBUF");
  }
  v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(dev.fd, VIDIOC_STREAMON, &type) < 0) fail(dev.path, "VIDIOC_STREAMON");
  dev.streaming = true;
}

std::shared_ptr<V4l2FrameSource::Device> open_device(const V4l2Options& o) {
  auto dev = std::make_shared<V4l2FrameSource::Device>();
  dev->path = o.device_path();
  dev->neg.path = dev->path;
  open_fd(*dev);
  check_capabilities(*dev);
  set_format(*dev, o);
  set_frame_rate(*dev, o);
  set_exposure_and_gain(*dev, o);
  map_buffers(*dev, o);
  start_streaming(*dev);
  spdlog::info("v4l2: negotiated {}", dev->neg.describe());
  return dev;
}

}  // namespace

V4l2FrameSource::V4l2FrameSource(V4l2Options options) : options_(std::move(options)) {
  options_.validate();
}

V4l2FrameSource::~V4l2FrameSource() {
  stop();
}

V4l2Negotiated V4l2FrameSource::probe(const V4l2Options& options) {
  options.validate();
  auto dev = open_device(options);
  dev->stream_off();
  return dev->neg;
}

void V4l2FrameSource::start(FrameSink& sink) {
  if (thread_.joinable()) throw std::logic_error("V4l2FrameSource: already started");
  first_ = open_device(options_);  // throws V4l2Error: the caller sees a bad config at once
  {
    std::lock_guard lock(mutex_);
    negotiated_ = first_->neg;
  }
  sink_ = &sink;
  thread_ = std::thread([this] { run(); });
}

void V4l2FrameSource::stop() {
  if (!thread_.joinable()) return;
  stop_.request();
  thread_.join();
  stop_.reset();
  sink_ = nullptr;
}

SourceStats V4l2FrameSource::stats() const {
  return {frames_, dropped_, errors_};
}

std::optional<V4l2Negotiated> V4l2FrameSource::negotiated() const {
  std::lock_guard lock(mutex_);
  return negotiated_;
}

std::string V4l2FrameSource::describe() const {
  auto n = negotiated();
  return "V4L2 " + (n ? n->describe() : options_.device_path() + " (not open)");
}

void V4l2FrameSource::run() {
  std::shared_ptr<Device> dev = std::move(first_);
  int backoff = options_.reopen_min_ms;
  std::string last_cause;
  while (!stop_.requested()) {
    if (!dev) {
      try {
        dev = open_device(options_);
        std::lock_guard lock(mutex_);
        negotiated_ = dev->neg;
      } catch (const V4l2Error& e) {
        if (e.what() != last_cause) {
          spdlog::warn("v4l2: reopen failed: {} (retrying, backoff up to {} ms)", e.what(),
                       options_.reopen_max_ms);
          last_cause = e.what();
        }
        if (!stop_.sleep(backoff)) break;
        backoff = std::min(backoff * 2, options_.reopen_max_ms);
        continue;
      }
      spdlog::info("v4l2: {} reopened", dev->path);
      last_cause.clear();
    }
    backoff = options_.reopen_min_ms;
    const std::string why = stream(dev);
    dev->stream_off();
    dev.reset();  // unmapped and closed once no frame holds a buffer
    if (stop_.requested()) break;
    ++errors_;
    spdlog::error("v4l2: {}; closing and reopening", why);
    if (!stop_.sleep(backoff)) break;
  }
  if (dev) dev->stream_off();
}

std::string V4l2FrameSource::stream(const std::shared_ptr<Device>& dev) {
  Stream st{dev, monotonic_ns()};
  while (!stop_.requested()) {
    std::string why;
    v4l2_buffer b{};
    if (!next_buffer(st, b, why)) {
      if (!why.empty()) return why;
      continue;
    }
    count_sequence(st, b.sequence);
    if (auto f = luma_frame(st, b)) {
      ++frames_;
      sink_->push_frame(*f);
    }
  }
  return "stopped";
}

bool V4l2FrameSource::next_buffer(Stream& st, v4l2_buffer& b, std::string& why) {
  Device& dev = *st.dev;
  std::array<pollfd, 2> p{{{dev.fd, POLLIN, 0}, {stop_.fd(), POLLIN, 0}}};
  const int r = ::poll(p.data(), p.size(), 500);
  if (r < 0 && errno != EINTR) {
    why = dev.path + ": poll: " + std::strerror(errno);
    return false;
  }
  if (stop_.requested()) {
    why = "stopped";
    return false;
  }
  if (r == 0 || !(p[0].revents & (POLLIN | POLLERR | POLLHUP | POLLNVAL))) {
    if (options_.stall_ms > 0 && monotonic_ns() - st.last_frame_ns >
                                     static_cast<std::int64_t>(options_.stall_ms) * 1'000'000) {
      why = dev.path + ": no frame for " + std::to_string(options_.stall_ms) + " ms (stalled)";
    }
    return false;
  }
  b = {};
  b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  b.memory = V4L2_MEMORY_MMAP;
  if (xioctl(dev.fd, VIDIOC_DQBUF, &b) < 0) {
    const int e = errno;
    if (e != EAGAIN) {
      why = dev.path + (device_lost(e) ? ": device lost: " : ": VIDIOC_DQBUF: ") + std::strerror(e);
    } else if (p[0].revents & (POLLERR | POLLHUP | POLLNVAL)) {
      why = dev.path + ": device error (poll)";
    }
    return false;
  }
  st.last_frame_ns = monotonic_ns();
  if (b.index >= dev.buffers.size()) {
    why = dev.path + ": driver returned a bad buffer index";
    return false;
  }
  return true;
}

// Frames the driver skipped: counted, and left as a gap in Frame::sequence
// (which, unlike the device's counter, keeps counting across reopens).
void V4l2FrameSource::count_sequence(Stream& st, std::uint32_t device_sequence) {
  if (st.have_seq && device_sequence > st.last_seq + 1) {
    dropped_ += device_sequence - st.last_seq - 1;
    next_sequence_ += device_sequence - st.last_seq - 1;
  }
  st.have_seq = true;
  st.last_seq = device_sequence;
}

std::optional<Frame> V4l2FrameSource::luma_frame(Stream& st, const v4l2_buffer& b) {
  const std::shared_ptr<Device>& dev = st.dev;
  const V4l2Negotiated& neg = dev->neg;
  const auto& buf = dev->buffers[b.index];
  const std::size_t used =
      std::min<std::size_t>(b.bytesused ? b.bytesused : buf.length, buf.length);
  // GREY/NV12 need the luma plane, YUYV its bytesperline rows (2 bytes a pixel).
  const std::size_t plane = static_cast<std::size_t>(neg.bytesperline) * neg.height;
  const bool truncated = neg.format != PixelFormat::Mjpeg && used < plane;
  if ((b.flags & V4L2_BUF_FLAG_ERROR) || truncated) {
    ++errors_;
    dev->queue(b.index);
    return std::nullopt;
  }
  Frame raw;
  raw.width = neg.width;
  raw.height = neg.height;
  raw.stride = neg.bytesperline;
  raw.format = neg.format;
  raw.data = std::span(static_cast<const std::uint8_t*>(buf.start), used);
  raw.sequence = next_sequence_++;
  raw.timestamp_ns = capture_time(st, b);
  // GREY and NV12 are passed on without a copy: the frame holds the buffer
  // and its last holder requeues it. Converted formats requeue at once.
  const bool zero_copy = neg.format == PixelFormat::Gray8 || neg.format == PixelFormat::Nv12;
  if (zero_copy) {
    const unsigned index = b.index;
    std::shared_ptr<Device> owner = dev;
    raw.keepalive = std::shared_ptr<const void>(
        buf.start, [owner, index](const void*) { owner->requeue(index); });
  }
  std::optional<Frame> luma;
  try {
    luma = to_luma(raw, pool_);
  } catch (const std::invalid_argument& e) {
    ++errors_;
    spdlog::debug("v4l2: {}: frame {} dropped: {}", dev->path, b.sequence, e.what());
  }
  if (!zero_copy) dev->queue(b.index);
  return luma;
}

std::int64_t V4l2FrameSource::capture_time(Stream& st, const v4l2_buffer& b) {
  if (st.dev->neg.monotonic_timestamps) {
    return static_cast<std::int64_t>(b.timestamp.tv_sec) * 1'000'000'000 +
           static_cast<std::int64_t>(b.timestamp.tv_usec) * 1000;
  }
  if (!st.warned_stamps) {
    spdlog::warn("v4l2: {}: timestamps not monotonic; using dequeue time", st.dev->path);
  }
  st.warned_stamps = true;
  return st.last_frame_ns;
}

}  // namespace wandrec::drivers
