#pragma once

#include <stdexcept>

namespace armlab::link {

// Configuration-time failures of the link (bad tables, no port, no reply at connect).
class LinkError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace armlab::link
