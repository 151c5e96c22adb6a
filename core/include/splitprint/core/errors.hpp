#pragma once
// The core's exception types. Messages are complete sentences naming the file (where there is one)
// and the reason, fit to show to a user as they are.

#include <stdexcept>
#include <string>

namespace splitprint::core {

// A file could not be read or written, or its content is not a mesh in the format it claims.
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The geometry violates what the operation needs (not closed, non-manifold, non-finite, ...).
class InvalidMesh : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Long geometry work was cancelled by its progress callback.
class Cancelled : public std::runtime_error {
 public:
  Cancelled() : std::runtime_error("cancelled") {}
};

}  // namespace splitprint::core
