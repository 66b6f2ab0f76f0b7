// SPDX-License-Identifier: MIT
#include "daemon/graph/graph.hpp"

namespace wandrec::daemon {

Graph::~Graph() {
  stop();
  while (!nodes_.empty()) nodes_.pop_back();
}

void Graph::stop() {
  if (stopped_) return;
  stopped_ = true;
  for (auto it = nodes_.rbegin(); it != nodes_.rend(); ++it) (*it)->stop();
}

std::vector<std::string> Graph::stop_order() const {
  std::vector<std::string> out;
  for (auto it = nodes_.rbegin(); it != nodes_.rend(); ++it) out.emplace_back((*it)->name());
  return out;
}

}  // namespace wandrec::daemon
