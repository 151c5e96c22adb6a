#include "bench_models.hpp"

#include <splitprint/core/validate.hpp>

#include <cstdlib>
#include <filesystem>
#include <map>

namespace splitprint::bench {

const core::Mesh& shared_model(const std::string& relative) {
  static std::map<std::string, core::Mesh> cache;
  auto it = cache.find(relative);
  if (it == cache.end()) {
    const char* env = std::getenv("SPLITPRINT_SHARED_DIR");
    const std::filesystem::path shared(env ? env : SPLITPRINT_SHARED_DIR);
    core::Mesh mesh = core::load_mesh(shared / "models" / relative).mesh;
    core::scale_uniform(mesh, kModelSize / core::bounding_box(mesh).longest_side());
    it = cache.emplace(relative, std::move(mesh)).first;
  }
  return it->second;
}

}  // namespace splitprint::bench
