// Pose prediction throughput by path length, and the share of recognition vs prediction in
// what POST /v1/predict does with objects (recognize, then one sampling round).
// Usage: bench_prediction [SHARED_DATA_DIR]
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>

#include "engine/ism/recognizer.hpp"
#include "engine/prediction/pose_predictor.hpp"
#include "engine/prediction/scene_sampler.hpp"
#include "server/cli/allocator.hpp"
#include "storage/database.hpp"
#include "storage/import/importers.hpp"
#include "storage/model_store.hpp"
#include "storage/scene_store.hpp"

using namespace asr;

namespace {
double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

int main(int argc, char** argv) {
  asr::server::keep_freed_memory_for_reuse();  // as the server runs
  // argv[1]: the folder holding asr-ros/ and asr-ros-objects/ (the repository's data/).
  const std::string data_dir = argc > 1 ? argv[1] : "data";
  const std::string data = data_dir + "/asr-ros";
  const std::string db_path =
      (std::filesystem::temp_directory_path() / "asr-bench-prediction.sqlite").string();
  std::filesystem::remove(db_path);
  storage::Database db(db_path);
  auto conn = db.acquire();
  for (const char* f : {"/recordings/story_1.sqlite", "/recordings/legacy/levels.sqlite"}) {
    storage::import_asr_ros_database(*conn, data + f, {});
  }
  std::printf("Pose prediction throughput (seed 1; 200,000 predictions per row)\n\n");
  std::printf(
      "| model | object | path length | predictions/s | compositions/s "
      "|\n|---|---|---:|---:|---:|\n");
  std::map<std::string, ism::IsmTree> trees;
  for (const char* cat : {"Gedeck_Ende", "Gedeck_Schrank_2", "pattern0"})
    trees[cat] = storage::load_model(*conn, cat)->tree;
  for (const auto& [cat, tree] : trees) {
    const prediction::PosePredictor p(tree);
    std::map<std::size_t, ism::MemberKey> by_length;
    for (const auto& [key, n] : tree.leaf_occurrences())
      by_length.emplace(p.path(key)->size(), key);
    for (const auto& [len, key] : by_length) {
      Rng rng(1);
      std::vector<geometry::Pose> out;
      out.reserve(200000);
      std::size_t comp = 0;
      const auto t0 = std::chrono::steady_clock::now();
      p.predict(geometry::Pose(), key, 200000, rng, out, &comp);
      const double s = ms_since(t0) / 1000.0;
      std::printf("| %s | %s | %zu | %.3g | %.3g |\n", cat.c_str(), key.type.c_str(), len,
                  200000 / s, comp / s);
    }
  }
  std::printf(
      "\nRecognition vs prediction for one /v1/predict round with objects (story_1, 4 trees, APO, "
      "20 draws)\n\n");
  std::printf(
      "| input | instances in buffer | predictions | recognition ms | prediction ms | prediction "
      "share |\n|---|---:|---:|---:|---:|---:|\n");
  std::map<std::string, std::unique_ptr<ism::Recognizer>> rec;
  std::map<std::string, std::unique_ptr<prediction::PosePredictor>> pred;
  std::map<std::string, prediction::CategoryModel> models;
  for (const char* cat : {"Gedeck_Ende", "Gedeck_Schrank_2", "Spuelkorb_3", "gedeck"}) {
    rec[cat] = std::make_unique<ism::Recognizer>(storage::load_model(*conn, cat)->tree,
                                                 ism::Compatibility::AsrRos);
    pred[cat] = std::make_unique<prediction::PosePredictor>(rec[cat]->tree());
    models[cat] =
        prediction::CategoryModel{pred[cat].get(), storage::get_category(*conn, cat)->snapshots};
  }
  const auto demo = storage::load_category_demonstration(*conn, "Gedeck_Ende");
  for (std::size_t n : {2u, 4u, 6u}) {
    scene::Snapshot input(demo.snapshots[0].begin(),
                          demo.snapshots[0].begin() + static_cast<long>(n));
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<prediction::BufferedInstance> buffer;
    for (const auto& [cat, r] : rec) {
      for (const auto& i : r->recognize(input, {})) {
        if (!i.missing.empty())
          buffer.push_back({i.id, i.category, i.confidence, i.reference_pose, i.missing});
      }
    }
    const double rec_ms = ms_since(t0);
    const auto t1 = std::chrono::steady_clock::now();
    const auto round = prediction::predict_round(buffer, models, {}, {});
    const double pred_ms = ms_since(t1);
    std::printf("| Gedeck_Ende #0, first %zu objects | %zu | %zu | %.2f | %.2f | %.1f%% |\n", n,
                buffer.size(), round.predictions.size(), rec_ms, pred_ms,
                100.0 * pred_ms / (rec_ms + pred_ms));
  }
  std::filesystem::remove(db_path);
  return 0;
}
