// SPDX-License-Identifier: MIT
#include "tests/hil/vivid_output.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace wandrec::hil {
namespace {

int xioctl(int fd, unsigned long req, void* arg) {
  int r;
  do r = ioctl(fd, req, arg);
  while (r < 0 && errno == EINTR);
  return r;
}

[[noreturn]] void fail(const std::string& what) {
  throw std::runtime_error(what + ": " + std::strerror(errno));
}

}  // namespace

VividOutput::VividOutput(const std::string& device, int width, int height, std::uint32_t fourcc) {
  fd_ = ::open(device.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) fail("open " + device);
  v4l2_format fmt{};
  fmt.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
  fmt.fmt.pix.width = static_cast<unsigned>(width);
  fmt.fmt.pix.height = static_cast<unsigned>(height);
  fmt.fmt.pix.pixelformat = fourcc;
  fmt.fmt.pix.field = V4L2_FIELD_NONE;
  if (xioctl(fd_, VIDIOC_S_FMT, &fmt) < 0) fail(device + ": VIDIOC_S_FMT (output)");
  if (fmt.fmt.pix.width != static_cast<unsigned>(width) ||
      fmt.fmt.pix.height != static_cast<unsigned>(height) || fmt.fmt.pix.pixelformat != fourcc) {
    errno = EINVAL;
    fail(device + ": output format not accepted as asked");
  }
  sizeimage_ = fmt.fmt.pix.sizeimage;
  bytesperline_ = static_cast<int>(fmt.fmt.pix.bytesperline);
  v4l2_requestbuffers req{};
  req.count = 4;
  req.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
  req.memory = V4L2_MEMORY_MMAP;
  if (xioctl(fd_, VIDIOC_REQBUFS, &req) < 0 || req.count < 2) fail(device + ": VIDIOC_REQBUFS");
  for (unsigned i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (xioctl(fd_, VIDIOC_QUERYBUF, &b) < 0) fail(device + ": VIDIOC_QUERYBUF");
    void* p = mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, b.m.offset);
    if (p == MAP_FAILED) fail(device + ": mmap");
    buffers_.push_back({p, b.length});
  }
}

VividOutput::~VividOutput() {
  stop();
  for (auto& b : buffers_) munmap(b.start, b.length);
  if (fd_ >= 0) ::close(fd_);
}

void VividOutput::fill(unsigned index) {
  const auto& f = frames_[next_++ % frames_.size()];
  std::memcpy(buffers_[index].start, f.data(), f.size());
  v4l2_buffer b{};
  b.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
  b.memory = V4L2_MEMORY_MMAP;
  b.index = index;
  b.bytesused = static_cast<unsigned>(f.size());
  b.field = V4L2_FIELD_NONE;
  if (xioctl(fd_, VIDIOC_QBUF, &b) < 0) fail("VIDIOC_QBUF (output)");
}

void VividOutput::start(std::vector<std::vector<std::uint8_t>> frames) {
  for (const auto& f : frames)
    if (f.size() != sizeimage_) throw std::invalid_argument("frame size differs from sizeimage");
  frames_ = std::move(frames);
  for (unsigned i = 0; i < buffers_.size(); ++i) fill(i);
  int type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
  if (xioctl(fd_, VIDIOC_STREAMON, &type) < 0) fail("VIDIOC_STREAMON (output)");
  thread_ = std::thread([this] { run(); });
}

void VividOutput::run() {
  try {
    while (!stopping_) {
      pollfd p{fd_, POLLOUT, 0};
      if (poll(&p, 1, 100) <= 0) continue;
      v4l2_buffer b{};
      b.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
      b.memory = V4L2_MEMORY_MMAP;
      if (xioctl(fd_, VIDIOC_DQBUF, &b) < 0) {
        if (errno == EAGAIN) continue;
        fail("VIDIOC_DQBUF (output)");
      }
      ++written_;
      fill(b.index);
    }
  } catch (const std::exception& e) {
    error_ = e.what();
  }
}

void VividOutput::stop() {
  if (!thread_.joinable()) return;
  stopping_ = true;
  thread_.join();
  int type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
  xioctl(fd_, VIDIOC_STREAMOFF, &type);
}

void set_control_by_name(const std::string& device, const std::string& name, int value) {
  const int fd = ::open(device.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) fail("open " + device);
  v4l2_queryctrl q{};
  q.id = V4L2_CTRL_FLAG_NEXT_CTRL;
  bool found = false;
  while (xioctl(fd, VIDIOC_QUERYCTRL, &q) == 0) {
    if (name == reinterpret_cast<const char*>(q.name)) {
      found = true;
      break;
    }
    q.id |= V4L2_CTRL_FLAG_NEXT_CTRL;
  }
  if (!found) {
    ::close(fd);
    errno = ENOENT;
    fail(device + ": no control named '" + name + "'");
  }
  v4l2_control c{q.id, value};
  const int r = xioctl(fd, VIDIOC_S_CTRL, &c);
  const int e = errno;
  ::close(fd);
  errno = e;
  if (r < 0) fail(device + ": setting '" + name + "'");
}

int get_control(const std::string& device, std::uint32_t id) {
  const int fd = ::open(device.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) fail("open " + device);
  v4l2_control c{id, 0};
  const int r = xioctl(fd, VIDIOC_G_CTRL, &c);
  const int e = errno;
  ::close(fd);
  errno = e;
  if (r < 0) fail(device + ": VIDIOC_G_CTRL " + std::to_string(id));
  return c.value;
}

std::pair<int, int> try_capture_size(const std::string& device, std::uint32_t fourcc, int width,
                                     int height) {
  const int fd = ::open(device.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) fail("open " + device);
  v4l2_format f{};
  f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  f.fmt.pix.width = static_cast<std::uint32_t>(width);
  f.fmt.pix.height = static_cast<std::uint32_t>(height);
  f.fmt.pix.pixelformat = fourcc;
  f.fmt.pix.field = V4L2_FIELD_NONE;
  const int r = xioctl(fd, VIDIOC_TRY_FMT, &f);
  const int e = errno;
  ::close(fd);
  errno = e;
  if (r < 0) fail(device + ": VIDIOC_TRY_FMT");
  return {static_cast<int>(f.fmt.pix.width), static_cast<int>(f.fmt.pix.height)};
}

}  // namespace wandrec::hil
