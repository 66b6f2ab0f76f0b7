// SPDX-License-Identifier: MIT
#pragma once
// Graph: owns wandrecd's nodes and stops them in one defined order, the
// daemon's single way down (in the spirit of Monado's xrt_frame_context).
//
// Nodes are added downstream first (a node is made with a reference to the
// one it pushes to), so stop() runs in the reverse order of adding: the
// sources stop first, then each stage after them, and every node's
// downstream is still alive while it stops. The destructor stops the graph
// if nobody did and then destroys the nodes in the same order.
//
// Threads: add() while building; stop() from one thread (the daemon's io
// thread or the destructor).
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "daemon/graph/node.hpp"

namespace wandrec::daemon {

// A node around an object that already knows how to stop (a source, the
// uploader): the graph owns it under `name`.
template <class T>
class OwnedNode final : public Node {
 public:
  OwnedNode(std::string name, std::unique_ptr<T> object)
      : name_(std::move(name)), object_(std::move(object)) {}
  std::string_view name() const override { return name_; }
  void stop() override { object_->stop(); }
  T& get() const { return *object_; }

 private:
  std::string name_;
  std::unique_ptr<T> object_;
};

class Graph {
 public:
  Graph() = default;
  ~Graph();
  Graph(const Graph&) = delete;
  Graph& operator=(const Graph&) = delete;

  template <class N>
  N& add(std::unique_ptr<N> node) {
    N& n = *node;
    nodes_.push_back(std::move(node));
    return n;
  }
  template <class N, class... Args>
  N& emplace(Args&&... args) {
    return add(std::make_unique<N>(std::forward<Args>(args)...));
  }
  // Takes an object with stop() under `name`; returns the object.
  template <class T>
  T& adopt(std::string name, std::unique_ptr<T> object) {
    return emplace<OwnedNode<T>>(std::move(name), std::move(object)).get();
  }

  // Stops every node, last added first; later calls do nothing.
  void stop();
  bool stopped() const { return stopped_; }
  // Node names in the order stop() stops them.
  std::vector<std::string> stop_order() const;

 private:
  std::vector<std::unique_ptr<Node>> nodes_;
  bool stopped_ = false;
};

}  // namespace wandrec::daemon
