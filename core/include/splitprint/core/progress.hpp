#pragma once
// Long geometry work reports progress and can be cancelled, like PrusaSlicer's throw_if_canceled.

#include <functional>
#include <string_view>

namespace splitprint::core {

// Called with a fraction in [0, 1] (or a negative value when unknown) and a short stage name.
// Returning false asks the work to stop: it then throws core::Cancelled.
using ProgressCallback = std::function<bool(double fraction, std::string_view stage)>;

}  // namespace splitprint::core
