#include "engine/saved_model.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

#include <nlohmann/json.hpp>

#include <driftflow/ar1_kalman.hpp>
#include <driftflow/error.hpp>
#include <driftflow/neighbour_model.hpp>
#include <driftflow/normaliser.hpp>
#include <driftflow/outlier_clip.hpp>
#include <driftflow/version.hpp>

#include "engine/output_file.hpp"
#include "engine/text.hpp"

namespace driftflow {

namespace {

using nlohmann::json;

constexpr int kFormatVersion = 1;
constexpr const char* kFormat = "driftflow-model";
constexpr char kDigits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

// The doubles as little-endian IEEE 754 bytes, in base64 (RFC 4648): exact, and a third the
// size of decimal text.
std::string encode(const std::vector<double>& values) {
  static_assert(std::endian::native == std::endian::little, "a little-endian machine");
  std::string bytes(values.size() * sizeof(double), '\0');
  if (!values.empty()) std::memcpy(bytes.data(), values.data(), bytes.size());
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    std::uint32_t n = static_cast<unsigned char>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) n |= static_cast<unsigned char>(bytes[i + 1]) << 8;
    if (i + 2 < bytes.size()) n |= static_cast<unsigned char>(bytes[i + 2]);
    out += kDigits[(n >> 18) & 63];
    out += kDigits[(n >> 12) & 63];
    out += i + 1 < bytes.size() ? kDigits[(n >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kDigits[n & 63] : '=';
  }
  return out;
}

bool decode(const std::string& text, std::vector<double>& values) {
  std::string bytes;
  std::uint32_t n = 0;
  int bits = 0;
  for (char c : text) {
    if (c == '=') break;
    const char* at = std::strchr(kDigits, c);
    if (!at || c == '\0') return false;
    n = (n << 6) | static_cast<std::uint32_t>(at - kDigits);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      bytes += static_cast<char>((n >> bits) & 0xff);
    }
  }
  if (bytes.size() % sizeof(double) != 0) return false;
  values.resize(bytes.size() / sizeof(double));
  if (!bytes.empty()) std::memcpy(values.data(), bytes.data(), bytes.size());
  return true;
}

json fitted_json(const LaneModel& m) {
  json f;
  json figures = json::object();
  for (const auto& [k, v] : m.figures) figures[k] = v;  // NaN is written as null
  f["figures"] = figures;
  if (const auto* c = m.find<OutlierClip>()) {
    f["clip"] = {
        {"mean", c->mean()}, {"std", c->std_dev()}, {"lower", c->lower()}, {"upper", c->upper()}};
  }
  if (const auto* n = m.find<Normaliser>()) f["normaliser"] = {{"lo", n->lo()}, {"hi", n->hi()}};
  // The prior window after every stage's fit: the series the phase-space store is made of.
  f["store_series"] = encode(m.prior);
  const Ar1Kalman* ar1 = m.find<Ar1Kalman>();
  if (const auto* b = m.find<LaneBranch>(); !ar1 && b && b->model)
    ar1 = b->model->find<Ar1Kalman>();
  if (ar1) {
    const Ar1Fit& a = ar1->fit();
    f["ar1"] = {{"mean", a.mean}, {"phi", a.phi}, {"w", a.w}, {"variance", a.variance}};
  }
  return json::parse(f.dump());  // as read back: NaN as null
}

// The first place where two JSON values differ, as "a.b" (empty when equal).
std::string first_difference(const json& a, const json& b, const std::string& at = "") {
  if (a.is_object() && b.is_object()) {
    for (const auto& [k, v] : a.items()) {
      const std::string path = at.empty() ? k : at + "." + k;
      if (!b.contains(k)) return path;
      if (std::string d = first_difference(v, b[k], path); !d.empty()) return d;
    }
    for (const auto& [k, v] : b.items()) {
      if (!a.contains(k)) return at.empty() ? k : at + "." + k;
    }
    return "";
  }
  if (a.is_array() && b.is_array() && a.size() == b.size()) {
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (std::string d = first_difference(a[i], b[i], at + "[" + std::to_string(i) + "]");
          !d.empty())
        return d;
    }
    return "";
  }
  return a == b ? "" : (at.empty() ? "(the whole)" : at);
}

// The value at a path of first_difference(): keys joined by '.', array elements as "[i]".
const json* find_path(const json& j, const std::string& path) {
  const json* at = &j;
  std::size_t i = 0;
  while (at && i < path.size()) {
    if (path[i] == '.') ++i;
    if (path[i] == '[') {
      const std::size_t close = path.find(']', i);
      const std::size_t k = std::stoul(path.substr(i + 1, close - i - 1));
      if (!at->is_array() || k >= at->size()) return nullptr;
      at = &(*at)[k];
      i = close + 1;
      continue;
    }
    const std::size_t end = path.find_first_of(".[", i);
    const std::string key = path.substr(i, end == std::string::npos ? end : end - i);
    if (!at->is_object() || !at->contains(key)) return nullptr;
    at = &(*at)[key];
    i = end == std::string::npos ? path.size() : end;
  }
  return at;
}

std::string value_at(const json& j, const std::string& path) {
  const json* v = find_path(j, path);
  if (!v) return "nothing";
  std::string s = v->dump();
  return s.size() > 60 ? s.substr(0, 57) + "..." : s;
}

}  // namespace

std::string model_options(const std::vector<StageConfig>& stages, std::uint64_t n_min) {
  json o;
  o["n_min"] = n_min;
  json list = json::array();
  for (const StageConfig& c : stages) {
    json s;
    s["type"] = c.type->name;
    for (const ParamSpec* p : c.type->params) {
      // The search changes no output (every search returns the same neighbours): a model
      // saved with one loads with another.
      if (p == &neighbour_params::search) continue;
      s[std::string(p->name)] = c.values.describe(*p);
    }
    list.push_back(s);
  }
  o["stages"] = list;
  return o.dump();
}

std::filesystem::path model_file(const std::filesystem::path& dir, const std::string& lane) {
  return dir / (lane + ".model.json");
}

void save_model(const std::filesystem::path& file, const LaneModel& model, const std::string& lane,
                const std::string& options) {
  const PriorRaw* raw = model.find<PriorRaw>();
  if (!raw) throw Error("lane " + lane + ": its prior window was not kept for saving");
  json j;
  j["format"] = kFormat;
  j["format_version"] = kFormatVersion;
  j["driftflow"] = version_string;
  j["lane"] = lane;
  j["options"] = json::parse(options);
  j["prior"] = encode(raw->values);
  j["fitted"] = fitted_json(model);
  std::error_code ec;
  std::filesystem::create_directories(file.parent_path(), ec);
  AtomicFile out(file.string());
  out.write(j.dump(1) + "\n");
  out.commit();
}

SavedModel load_model(const std::filesystem::path& file, const std::string& lane,
                      const std::string& options) {
  const std::string where = file.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    throw IoError(where + ": no saved model for lane " + lane +
                  " (driftflow filter and run save one with --save-model, a compensator with "
                  "save())");
  }
  std::ifstream in(file, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object() || j.value("format", "") != kFormat) {
    throw Error(where + ": not a driftflow model");
  }
  if (j.value("format_version", 0) != kFormatVersion) {
    throw Error(where + ": a model of format version " +
                std::to_string(j.value("format_version", 0)) + ", this driftflow reads version " +
                std::to_string(kFormatVersion));
  }
  const std::string version = j.value("driftflow", "");
  if (version != version_string) {
    throw Error(where + ": saved by driftflow " + version + ", this is " + version_string +
                ": fit the lane again and save it (--save-model)");
  }
  SavedModel m;
  m.lane = j.value("lane", "");
  if (m.lane != lane) {
    throw Error(where + ": the model of lane " + m.lane + ", not of lane " + lane);
  }
  const json want = json::parse(options);
  const json& had = j.contains("options") ? j["options"] : json();
  if (const std::string d = first_difference(had, want); !d.empty()) {
    throw Error(where + ": fitted with other options: " + d + " was " + value_at(had, d) +
                ", this run has " + value_at(want, d));
  }
  if (!j.contains("prior") || !j["prior"].is_string() || !decode(j["prior"], m.prior) ||
      m.prior.size() != want.value("n_min", std::uint64_t{0})) {
    throw Error(where + ": its prior window is damaged");
  }
  m.fitted = j.contains("fitted") ? j["fitted"].dump() : "{}";
  return m;
}

void check_refit(const SavedModel& saved, const LaneModel& refit,
                 const std::filesystem::path& file) {
  const json had = json::parse(saved.fitted);
  const json now = fitted_json(refit);
  if (const std::string d = first_difference(had, now); !d.empty()) {
    throw Error(file.string() + ": the saved " + d + " (" + value_at(had, d) +
                ") is not what this build fits on the saved window (" + value_at(now, d) +
                "): the model was changed, or saved by a build that computes differently");
  }
}

std::shared_ptr<LaneModel> fit_saved(PriorWindow& prior, std::span<StageRunner> runners,
                                     const std::vector<double>& window) {
  std::vector<Sample> batch(window.size());
  for (std::size_t i = 0; i < window.size(); ++i) batch[i].raw = batch[i].value = window[i];
  std::shared_ptr<LaneModel> model = prior.mark(batch, 0);
  if (!model) throw Error("the saved window is shorter than n_min");
  for (StageRunner& r : runners) r.run(batch, 0, model.get());
  return model;
}

}  // namespace driftflow
