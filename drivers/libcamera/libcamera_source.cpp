// SPDX-License-Identifier: MIT
#include "drivers/libcamera/libcamera_source.hpp"

#include <libcamera/control_ids.h>
#include <libcamera/formats.h>
#include <libcamera/framebuffer_allocator.h>
#include <libcamera/request.h>
#include <spdlog/spdlog.h>
#include <sys/mman.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <map>
#include <stdexcept>
#include <vector>

#include "drivers/libcamera/libcamera_compat.hpp"
#include "drivers/luma.hpp"

namespace wandrec::drivers {

namespace lc = libcamera;

namespace libcamera_compat {
std::shared_ptr<lc::CameraManager> shared_camera_manager() {
  static std::mutex m;
  static std::weak_ptr<lc::CameraManager> shared;
  std::lock_guard lock(m);
  if (auto cm = shared.lock()) return cm;
  auto cm = std::shared_ptr<lc::CameraManager>(new lc::CameraManager, [](lc::CameraManager* p) {
    p->stop();
    delete p;
  });
  if (int r = cm->start(); r < 0) {
    throw std::runtime_error("libcamera: CameraManager::start failed: " +
                             std::string(std::strerror(-r)));
  }
  shared = cm;
  return cm;
}
}  // namespace libcamera_compat

std::string LibcameraNegotiated::describe() const {
  return camera_id + ": " + pixel_format + " " + std::to_string(width) + "x" +
         std::to_string(height) + " stride " + std::to_string(stride) + ", " +
         std::to_string(buffers) + " buffers";
}

// Everything libcamera: shared with the keepalives of zero-copy frames so a
// held frame keeps its buffer mapped. Two locks: callback_mutex serialises
// sink calls against stop(); queue_mutex guards `running` and requeueing
// (taken by keepalive deleters on any thread).
struct LibcameraFrameSource::State : std::enable_shared_from_this<State> {
  std::shared_ptr<lc::CameraManager> manager;
  std::shared_ptr<lc::Camera> camera;
  bool acquired = false;
  bool started = false;
  std::unique_ptr<lc::CameraConfiguration> config;
  lc::Stream* stream = nullptr;
  std::unique_ptr<lc::FrameBufferAllocator> allocator;
  struct Map {
    void* addr = MAP_FAILED;
    std::size_t length = 0;
  };
  std::vector<Map> maps;
  std::map<const lc::FrameBuffer*, std::vector<std::span<const std::uint8_t>>> planes;
  std::vector<std::unique_ptr<lc::Request>> requests;
  LibcameraNegotiated neg;

  std::mutex queue_mutex;
  bool running = false;
  std::mutex callback_mutex;
  FrameSink* sink = nullptr;
  std::atomic<std::uint64_t> frames{0}, dropped{0}, errors{0};
  bool have_seq = false;
  unsigned last_seq = 0;
  std::uint64_t next_seq = 0;
  BufferPool pool;  // luma of converted formats

  ~State() {
    {
      std::lock_guard lock(callback_mutex);  // no sink call from here on
      sink = nullptr;
    }
    if (started) camera->stop();
    if (camera) camera->requestCompleted.disconnect(this);
    requests.clear();
    if (allocator && stream) allocator->free(stream);
    allocator.reset();
    for (auto& m : maps) {
      if (m.addr != MAP_FAILED) ::munmap(m.addr, m.length);
    }
    if (acquired) camera->release();
    camera.reset();
    manager.reset();
  }

  void requeue(lc::Request* req) {
    std::lock_guard lock(queue_mutex);
    if (!running) return;
    req->reuse(lc::Request::ReuseBuffers);
    if (camera->queueRequest(req) < 0) ++errors;
  }

  void on_complete(lc::Request* req);

  // The steps of start(), in order; each throws naming the camera.
  void select_camera(const LibcameraOptions& o);
  void configure(const LibcameraOptions& o);
  void map_buffers();
  lc::ControlList controls(const LibcameraOptions& o) const;
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("libcamera: " + camera->id() + ": " + what);
  }
};

namespace {

const std::map<std::string, lc::PixelFormat>& format_table() {
  static const std::map<std::string, lc::PixelFormat> t{
      {"YUV420", lc::formats::YUV420}, {"NV12", lc::formats::NV12},
      {"R8", lc::formats::R8},         {"YUYV", lc::formats::YUYV},
      {"RGB888", lc::formats::RGB888}, {"BGR888", lc::formats::BGR888}};
  return t;
}

std::string format_name(const lc::PixelFormat& f) {
  for (const auto& [name, pf] : format_table()) {
    if (pf == f) return name;
  }
  return f.toString();
}

}  // namespace

void LibcameraFrameSource::State::on_complete(lc::Request* req) {
  if (req->status() == lc::Request::RequestCancelled) return;
  std::lock_guard cb(callback_mutex);
  if (!sink) return;
  auto self = weak_from_this().lock();  // null while this State is being destroyed
  if (!self) return;
  auto it = req->buffers().find(stream);
  if (it == req->buffers().end()) return;
  const lc::FrameBuffer* fb = it->second;
  const lc::FrameMetadata& md = fb->metadata();
  if (md.status != lc::FrameMetadata::FrameSuccess) {
    ++errors;
    requeue(req);
    return;
  }
  if (have_seq && md.sequence > last_seq + 1) dropped += md.sequence - last_seq - 1;
  have_seq = true;
  last_seq = md.sequence;

  Frame raw;
  raw.width = neg.width;
  raw.height = neg.height;
  raw.stride = neg.stride;
  raw.data = planes.at(fb)[0];
  raw.sequence = next_seq++;
  const auto stamp = req->metadata().get(lc::controls::SensorTimestamp);
  raw.timestamp_ns = stamp ? *stamp : static_cast<std::int64_t>(md.timestamp);
  const std::string& fmt = neg.pixel_format;
  // YUV420, NV12 and R8 lead with the luma plane: passed on without a copy,
  // the last holder of the frame requeues the request. Converted formats
  // requeue at once.
  const bool zero_copy = fmt == "YUV420" || fmt == "NV12" || fmt == "R8";
  // libcamera's RGB888 is stored B,G,R in memory, BGR888 R,G,B.
  raw.format = fmt == "R8"       ? PixelFormat::Gray8
               : zero_copy       ? PixelFormat::Nv12
               : fmt == "YUYV"   ? PixelFormat::Yuyv
               : fmt == "RGB888" ? PixelFormat::Bgr24
                                 : PixelFormat::Rgb24;
  if (zero_copy) {
    raw.keepalive = std::shared_ptr<const void>(raw.data.data(),
                                                [self, req](const void*) { self->requeue(req); });
  }
  Frame f;
  try {
    f = to_luma(raw, pool);
  } catch (const std::invalid_argument&) {
    ++errors;
    if (!zero_copy) requeue(req);
    return;
  }
  if (!zero_copy) requeue(req);
  ++frames;
  sink->push_frame(f);
}

LibcameraFrameSource::LibcameraFrameSource(LibcameraOptions options)
    : options_(std::move(options)) {
  options_.validate();
}

LibcameraFrameSource::~LibcameraFrameSource() {
  stop();
  state_.reset();
}

std::optional<LibcameraNegotiated> LibcameraFrameSource::negotiated() const {
  if (!state_) return std::nullopt;
  return state_->neg;
}

SourceStats LibcameraFrameSource::stats() const {
  if (!state_) return {};
  return {state_->frames, state_->dropped, state_->errors};
}

std::string LibcameraFrameSource::describe() const {
  if (state_) return "libcamera " + state_->neg.describe();
  return "libcamera " +
         (options_.camera_id.empty() ? "camera #" + std::to_string(options_.index)
                                     : options_.camera_id) +
         " (not started)";
}

void LibcameraFrameSource::State::select_camera(const LibcameraOptions& o) {
  auto cams = manager->cameras();
  std::sort(cams.begin(), cams.end(),
            [](const auto& a, const auto& b) { return a->id() < b->id(); });
  std::string ids;
  for (const auto& c : cams) ids += (ids.empty() ? "" : ", ") + c->id();
  if (!o.camera_id.empty()) {
    camera = manager->get(o.camera_id);
    if (!camera) {
      throw std::runtime_error("libcamera: no camera '" + o.camera_id +
                               "' (cameras: " + (ids.empty() ? "none" : ids) + ")");
    }
  } else {
    if (o.index >= static_cast<int>(cams.size())) {
      throw std::runtime_error("libcamera: no camera #" + std::to_string(o.index) + " (" +
                               std::to_string(cams.size()) + " found" +
                               (ids.empty() ? "" : ": " + ids) + ")");
    }
    camera = cams[static_cast<std::size_t>(o.index)];
  }
  if (camera->acquire() < 0) fail("cannot acquire (in use by another process?)");
  acquired = true;
}

void LibcameraFrameSource::State::configure(const LibcameraOptions& o) {
  config = libcamera_compat::generate_configuration(*camera, lc::StreamRole::VideoRecording);
  if (!config || config->empty()) fail("no configuration for a video stream");
  lc::StreamConfiguration& sc = config->at(0);
  sc.pixelFormat = format_table().at(o.pixel_format);
  sc.size = lc::Size(static_cast<unsigned>(o.width), static_cast<unsigned>(o.height));
  if (o.buffers > 0) sc.bufferCount = static_cast<unsigned>(o.buffers);
  const auto status = config->validate();
  if (status == lc::CameraConfiguration::Invalid)
    fail("configuration " + sc.toString() + " invalid");
  const std::string got = format_name(sc.pixelFormat);
  if (!libcamera_format_supported(got)) {
    fail("camera offers " + got + " instead of " + o.pixel_format +
         "; choose one of the pixel_format values in docs/config-drivers.md");
  }
  if (sc.size != lc::Size(static_cast<unsigned>(o.width), static_cast<unsigned>(o.height))) {
    // The camera model is calibrated for one size: refuse another one here
    // rather than have the tracker reject every frame.
    fail("asked " + std::to_string(o.width) + "x" + std::to_string(o.height) +
         ", the camera offers " + sc.size.toString() +
         " instead: set camera.libcamera.width/height to a size it delivers (with a camera model "
         "calibrated for it)");
  }
  if (status == lc::CameraConfiguration::Adjusted) {
    spdlog::warn("libcamera: {}: asked {} {}x{}, adjusted to {}", camera->id(), o.pixel_format,
                 o.width, o.height, sc.toString());
  }
  if (camera->configure(config.get()) < 0) fail("configure " + sc.toString() + " failed");
  stream = sc.stream();
  neg = {camera->id(),
         got,
         static_cast<int>(sc.size.width),
         static_cast<int>(sc.size.height),
         static_cast<int>(sc.stride),
         0};
}

void LibcameraFrameSource::State::map_buffers() {
  allocator = std::make_unique<lc::FrameBufferAllocator>(camera);
  if (allocator->allocate(stream) < 0) fail("buffer allocation failed");
  for (const auto& buf : allocator->buffers(stream)) {
    // Map each dmabuf once, over the span of all planes that live in it.
    std::map<int, std::size_t> extent;
    for (const auto& p : buf->planes()) {
      extent[p.fd.get()] =
          std::max<std::size_t>(extent[p.fd.get()], std::size_t{p.offset} + p.length);
    }
    std::map<int, const std::uint8_t*> base;
    for (auto [fd, len] : extent) {
      void* addr = ::mmap(nullptr, len, PROT_READ, MAP_SHARED, fd, 0);
      if (addr == MAP_FAILED) fail("mmap of a frame buffer failed");
      maps.push_back({addr, len});
      base[fd] = static_cast<const std::uint8_t*>(addr);
    }
    auto& spans = planes[buf.get()];
    for (const auto& p : buf->planes()) spans.emplace_back(base[p.fd.get()] + p.offset, p.length);
    auto req = camera->createRequest();
    if (!req || req->addBuffer(stream, buf.get()) < 0) fail("cannot create a request");
    requests.push_back(std::move(req));
  }
  neg.buffers = static_cast<int>(requests.size());
}

lc::ControlList LibcameraFrameSource::State::controls(const LibcameraOptions& o) const {
  lc::ControlList list;
  const auto& info = camera->controls();
  auto supported = [&info](const lc::ControlId& c) { return info.find(&c) != info.end(); };
  if (o.exposure_us) {
    if (supported(lc::controls::ExposureTime)) {
      list.set(lc::controls::AeEnable, false);
      list.set(lc::controls::ExposureTime, static_cast<std::int32_t>(*o.exposure_us));
    } else {
      spdlog::warn("libcamera: {}: ExposureTime not supported; left to the camera", camera->id());
    }
  }
  if (o.analogue_gain) {
    if (supported(lc::controls::AnalogueGain)) {
      list.set(lc::controls::AnalogueGain, static_cast<float>(*o.analogue_gain));
    } else {
      spdlog::warn("libcamera: {}: AnalogueGain not supported; left to the camera", camera->id());
    }
  }
  if (o.frame_duration_us) {
    if (supported(lc::controls::FrameDurationLimits)) {
      list.set(lc::controls::FrameDurationLimits,
               {o.frame_duration_us->first, o.frame_duration_us->second});
    } else {
      spdlog::warn("libcamera: {}: FrameDurationLimits not supported; left to the camera",
                   camera->id());
    }
  }
  return list;
}

void LibcameraFrameSource::start(FrameSink& sink) {
  if (state_) throw std::logic_error("LibcameraFrameSource: already started");
  auto st = std::make_shared<State>();
  st->manager = libcamera_compat::shared_camera_manager();
  st->select_camera(options_);
  st->configure(options_);
  st->map_buffers();
  lc::ControlList controls = st->controls(options_);

  st->camera->requestCompleted.connect(st.get(), &State::on_complete);
  st->sink = &sink;
  {
    std::lock_guard lock(st->queue_mutex);
    st->running = true;
  }
  if (st->camera->start(&controls) < 0) st->fail("start failed");
  st->started = true;
  for (auto& r : st->requests) {
    if (st->camera->queueRequest(r.get()) < 0) st->fail("queueing a request failed");
  }
  spdlog::info("libcamera {}.{}.{}: negotiated {}", libcamera_compat::kVersionMajor,
               libcamera_compat::kVersionMinor, libcamera_compat::kVersionPatch,
               st->neg.describe());
  state_ = std::move(st);
}

void LibcameraFrameSource::stop() {
  if (!state_) return;
  State& st = *state_;
  {
    std::lock_guard lock(st.queue_mutex);
    st.running = false;
  }
  {
    std::lock_guard lock(st.callback_mutex);  // waits for a push in progress
    st.sink = nullptr;
  }
  if (st.started) {
    st.camera->stop();
    st.started = false;
  }
}

}  // namespace wandrec::drivers
