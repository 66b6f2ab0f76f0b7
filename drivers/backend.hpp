// SPDX-License-Identifier: MIT
#pragma once
// What a back end is to the daemon: a name, a reader for its options table
// and a factory. Each drivers/<x>/ folder describes its back ends with these
// (e.g. drivers/v4l2/v4l2_backend.hpp); drivers/registry.hpp lists the ones
// of this build. Config reading and source selection iterate that list, so
// they name no back end themselves.
//
// A back end whose library is not built in (WANDREC_WITH_LIBCAMERA=OFF, ...)
// is still listed: its options parse, so a config stays checkable, but it has
// no factory and choosing it is a config error naming the built-in choices.
#include <any>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace wandrec {
class TomlReader;
}

namespace wandrec::drivers {

class FrameSource;
class EventSource;
class StatusLed;
class ReplayClock;

// What an option reader needs beyond its table.
struct OptionContext {
  std::filesystem::path base_dir;  // relative paths in the file resolve here

  // A required, non-empty path key of `r`, made absolute against base_dir.
  std::filesystem::path path(TomlReader& r, std::string_view key) const;
};

// Shared by the factories of one daemon's sources, called camera first.
struct SourceContext {
  // Replay sources share one; the first to need it fixes its pace
  // (replay_backend.hpp).
  std::shared_ptr<ReplayClock> clock;
  bool lossless = false;  // set by a camera whose every frame must be tracked
};

template <class Product>
struct Backend {
  std::string name;   // the value that chooses it ("v4l2")
  std::string table;  // its options table, dotted from the file's root ("camera.v4l2")
  // Reads and validates the options table (InputError naming file:line:
  // key); calls finish() on it.
  std::function<std::any(TomlReader&, const OptionContext&)> read_options;
  // Empty when the back end is not built in. Throws the back end's own error
  // when it cannot start from these options.
  std::function<std::unique_ptr<Product>(const std::any& options, SourceContext&)> make;
  // One line for `wandrecd --check`: what the options select.
  std::function<std::string(const std::any& options)> describe;

  bool built_in() const { return static_cast<bool>(make); }
};

using CameraBackend = Backend<FrameSource>;
using ButtonBackend = Backend<EventSource>;
using StatusLedBackend = Backend<StatusLed>;

// A back end over its own options type: the std::any conversions written
// once. `make` may be empty (not built in).
template <class Product, class Options>
Backend<Product> typed_backend(
    const std::string& name, const std::string& table,
    std::function<Options(TomlReader&, const OptionContext&)> read_options,
    std::function<std::unique_ptr<Product>(const Options&, SourceContext&)> make,
    std::function<std::string(const Options&)> describe) {
  Backend<Product> b;
  b.name = name;
  b.table = table;
  b.read_options = [read = std::move(read_options)](TomlReader& r, const OptionContext& ctx) {
    return std::any(read(r, ctx));
  };
  if (make) {
    b.make = [make = std::move(make)](const std::any& options, SourceContext& ctx) {
      return make(std::any_cast<const Options&>(options), ctx);
    };
  }
  b.describe = [describe = std::move(describe)](const std::any& options) {
    return describe(std::any_cast<const Options&>(options));
  };
  return b;
}

// A back end chosen by the config, with its options.
struct BackendChoice {
  std::string name;  // empty: nothing chosen (no status LED configured)
  std::any options;  // the back end's own options type

  template <class Options>
  const Options& options_as() const {
    return std::any_cast<const Options&>(options);
  }
};

// The names of `backends`, in registry order; only the built-in ones when
// `built_in_only`.
template <class Product>
std::vector<std::string> backend_names(const std::vector<Backend<Product>>& backends,
                                       bool built_in_only) {
  std::vector<std::string> names;
  for (const auto& b : backends) {
    if (!built_in_only || b.built_in()) names.push_back(b.name);
  }
  return names;
}

template <class Product>
const Backend<Product>* find_backend(const std::vector<Backend<Product>>& backends,
                                     std::string_view name) {
  for (const auto& b : backends) {
    if (b.name == name) return &b;
  }
  return nullptr;
}

}  // namespace wandrec::drivers
