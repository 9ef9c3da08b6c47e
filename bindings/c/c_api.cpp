// The C API (driftflow/driftflow.h) over driftflow::Compensator: every exception is caught here
// and turned into a status and a message.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <new>
#include <string>
#include <type_traits>

#include <driftflow/compensator.hpp>
#include <driftflow/driftflow.h>
#include <driftflow/error.hpp>
#include <driftflow/version.hpp>

struct driftflow_compensator {
  driftflow::Compensator compensator;
  mutable std::string error;  // the last failure of a call on it, const ones included
};

namespace {

thread_local std::string last_error;

// 0.1.0's struct ends at rest_hold.
constexpr std::size_t kV1Size = offsetof(driftflow_options, p0);

// The driftflow_adaptive value of a built-in rule's name (the enum's values are Adaptive's).
int adaptive_index(const std::string& name) {
  for (int i = 0; i < 4; ++i)
    if (driftflow::RuleName(static_cast<driftflow::Adaptive>(i)).str() == name) return i;
  return -1;
}

// Keeps the message; never throws (a message that cannot be stored is dropped).
driftflow_status fail(driftflow_status s, const char* message,
                      const driftflow_compensator* c = nullptr) noexcept {
  try {
    last_error = message;
    if (c) c->error = message;
  } catch (...) {
    last_error.clear();
    if (c) c->error.clear();
  }
  return s;
}

// Runs f, mapping what it throws to a status. `bad` is the status of a driftflow::Error.
template <class F>
driftflow_status guarded(driftflow_status bad, const driftflow_compensator* c, F&& f) noexcept {
  try {
    f();
    return DRIFTFLOW_OK;
  } catch (const driftflow::Error& e) {
    return fail(bad, e.what(), c);
  } catch (const std::bad_alloc&) {
    return fail(DRIFTFLOW_OUT_OF_MEMORY, "out of memory", c);
  } catch (const std::exception& e) {
    return fail(DRIFTFLOW_INTERNAL, e.what(), c);
  } catch (...) {
    return fail(DRIFTFLOW_INTERNAL, "an unknown exception", c);
  }
}

// Each member of driftflow_options and the declaration it fills, named once: reading a struct,
// filling one with the defaults and checking its enums all go over this list and the fields
// of CompensatorOptions tied to the same declarations (compensator_fields, akf_fields).
struct Member {
  const char* name;
  const driftflow::ParamSpec* spec;
  std::size_t offset;
  bool integer;  // an int (an enum's value, a count), else a double
};
#define DRIFTFLOW_MEMBER(member, spec)                              \
  Member {                                                          \
#member, &driftflow::spec, offsetof(driftflow_options, member), \
        std::is_same_v < decltype(driftflow_options::member), int>  \
  }
constexpr Member kMembers[] = {
    DRIFTFLOW_MEMBER(method, compensator_params::method),
    DRIFTFLOW_MEMBER(n_min, compensator_params::n_min),
    DRIFTFLOW_MEMBER(n_max, neighbour_params::n_max),
    DRIFTFLOW_MEMBER(tau, neighbour_params::tau),
    DRIFTFLOW_MEMBER(m, neighbour_params::m),
    DRIFTFLOW_MEMBER(l, neighbour_params::l),
    DRIFTFLOW_MEMBER(transition, akf_params::transition),
    DRIFTFLOW_MEMBER(adaptive, akf_params::adaptive),
    DRIFTFLOW_MEMBER(clip_apply, outlier_clip_params::apply),
    DRIFTFLOW_MEMBER(q, akf_params::q),
    DRIFTFLOW_MEMBER(r, akf_params::r),
    DRIFTFLOW_MEMBER(motion_gate, akf_params::motion_gate),
    DRIFTFLOW_MEMBER(rest_hold, akf_params::rest_hold),
    DRIFTFLOW_MEMBER(p0, akf_params::p0),
    DRIFTFLOW_MEMBER(k_sigma, outlier_clip_params::k_sigma),
    DRIFTFLOW_MEMBER(t_max, cc_params::t_max),
    DRIFTFLOW_MEMBER(tau_rule, cc_params::tau_rule),
    DRIFTFLOW_MEMBER(m_rule, cc_params::m_rule),
    DRIFTFLOW_MEMBER(m_max, cc_params::m_max),
    DRIFTFLOW_MEMBER(theiler, neighbour_params::theiler),
    DRIFTFLOW_MEMBER(search, neighbour_params::search),
    DRIFTFLOW_MEMBER(ridge, akf_params::ridge),
    DRIFTFLOW_MEMBER(fading_factor, akf_params::fading_factor),
    DRIFTFLOW_MEMBER(r_bound, akf_params::r_bound),
    DRIFTFLOW_MEMBER(min_rate, akf_params::min_rate),
};
#undef DRIFTFLOW_MEMBER

template <class T, std::size_t N>
constexpr bool each_has_a_member(const driftflow::ParamField<T> (&fields)[N]) {
  for (const auto& f : fields) {
    bool found = false;
    for (const Member& m : kMembers) found = found || m.spec == f.spec;
    if (!found) return false;
  }
  return true;
}
// Every option of CompensatorOptions is reachable from C: a field added to the options without
// a member here does not compile.
static_assert(each_has_a_member(driftflow::compensator_fields) &&
                  each_has_a_member(driftflow::akf_fields) &&
                  std::size(kMembers) ==
                      std::size(driftflow::compensator_fields) + std::size(driftflow::akf_fields),
              "driftflow_options and CompensatorOptions differ");

// The member of a declaration; every field has one (the static_assert above).
const Member& member_of(const driftflow::ParamSpec& spec) noexcept {
  const Member* found = &kMembers[0];
  for (const Member& m : kMembers)
    if (m.spec == &spec) found = &m;
  return *found;
}

// The C adaptive is an index of the built-in rules (their enum's order), the C++ one a name.
constexpr int kBuiltinRules = 4;

// A caller's struct as the source of the options' fields. Members past its struct_size (a
// struct of an earlier version) read as their defaults.
class StructSource final : public driftflow::ParamSource {
 public:
  explicit StructSource(const driftflow_options& o) : o_(o) {}
  double number(const driftflow::ParamSpec& p) const override {
    const Member& m = member_of(p);
    if (m.offset >= o_.struct_size) return driftflow::param_default<double>(p);
    const char* at = reinterpret_cast<const char*>(&o_) + m.offset;
    if (m.integer) {
      int v;
      std::memcpy(&v, at, sizeof v);
      return v;
    }
    double v;
    std::memcpy(&v, at, sizeof v);
    return v;
  }
  std::string text(const driftflow::ParamSpec& p) const override {
    return driftflow::RuleName(static_cast<driftflow::Adaptive>(static_cast<int>(number(p)))).str();
  }

 private:
  const driftflow_options& o_;
};

// "transition: not 0 (paper) or 1 (local_linear)" when an enum's value is none of its choices.
std::string enum_problem(const Member& m, int value) {
  const int count =
      driftflow::is_rule_choice(*m.spec) ? kBuiltinRules : static_cast<int>(m.spec->choices.size());
  if (value >= 0 && value < count) return {};
  std::string s = std::string(m.name) + ": not ";
  for (int i = 0; i < count; ++i) {
    if (i > 0) s += i + 1 == count ? " or " : ", ";
    const std::string name = driftflow::is_rule_choice(*m.spec)
                                 ? driftflow::RuleName(static_cast<driftflow::Adaptive>(i)).str()
                                 : std::string(m.spec->choices[static_cast<std::size_t>(i)]);
    s += std::to_string(i) + " (" + name + ")";
  }
  return s;
}

driftflow_status to_options(const driftflow_options& o, driftflow::CompensatorOptions& out) {
  // A struct that driftflow_options_init did not fill, or one of a layout this library does
  // not know. 0.1.0's struct ends at rest_hold: a program built against it gets the defaults
  // of the later fields.
  if (o.struct_size != sizeof(driftflow_options) && o.struct_size != kV1Size)
    return fail(DRIFTFLOW_INVALID_ARGUMENT,
                "options: struct_size is not the size of a driftflow_options this library knows; "
                "fill the struct with driftflow_options_init first");
  const StructSource source(o);
  for (const Member& m : kMembers) {
    if (m.spec->type != driftflow::ParamType::choice && !driftflow::is_rule_choice(*m.spec))
      continue;
    if (const std::string p = enum_problem(m, static_cast<int>(source.number(*m.spec))); !p.empty())
      return fail(DRIFTFLOW_INVALID_ARGUMENT, p.c_str());
  }
  out = driftflow::CompensatorOptions{};
  driftflow::read_fields<driftflow::CompensatorOptions>(driftflow::compensator_fields, out, source);
  driftflow::read_fields<driftflow::AkfParams>(driftflow::akf_fields, out, source);
  return DRIFTFLOW_OK;
}

// Writes `value` into the member of `o`.
void store(driftflow_options& o, const Member& m, double value) {
  char* at = reinterpret_cast<char*>(&o) + m.offset;
  if (m.integer) {
    const int v = static_cast<int>(value);
    std::memcpy(at, &v, sizeof v);
  } else {
    std::memcpy(at, &value, sizeof value);
  }
}

// The defaults of every member, from CompensatorOptions{}.
driftflow_options default_options() {
  driftflow_options full{};
  const driftflow::CompensatorOptions d;
  for (const auto& f : driftflow::compensator_fields) store(full, member_of(*f.spec), f.number(d));
  for (const auto& f : driftflow::akf_fields) {
    const double v = driftflow::is_rule_choice(*f.spec) ? adaptive_index(d.rule()) : f.number(d);
    store(full, member_of(*f.spec), v);
  }
  return full;
}

}  // namespace

extern "C" {

const char* driftflow_version(void) noexcept {
  return driftflow::version_string;
}

const char* driftflow_status_text(driftflow_status s) noexcept {
  switch (s) {
    case DRIFTFLOW_OK:
      return "ok";
    case DRIFTFLOW_INVALID_ARGUMENT:
      return "invalid argument";
    case DRIFTFLOW_BAD_DATA:
      return "bad data";
    case DRIFTFLOW_NOT_READY:
      return "not ready";
    case DRIFTFLOW_OUT_OF_MEMORY:
      return "out of memory";
    case DRIFTFLOW_INTERNAL:
      return "internal error";
    case DRIFTFLOW_IO_ERROR:
      return "a file cannot be read or written";
  }
  return "unknown status";
}

const char* driftflow_last_error(void) noexcept {
  return last_error.c_str();
}

driftflow_status driftflow_options_init_size(driftflow_options* o, size_t size) noexcept {
  if (!o) return fail(DRIFTFLOW_INVALID_ARGUMENT, "driftflow_options_init: options is NULL");
  if (size != sizeof(driftflow_options) && size != kV1Size)
    return fail(DRIFTFLOW_INVALID_ARGUMENT,
                ("driftflow_options_init_size: " + std::to_string(size) +
                 " bytes is the size of no driftflow_options this library knows (" +
                 std::to_string(sizeof(driftflow_options)) + ", or 0.1.0's " +
                 std::to_string(kV1Size) + "); built against a newer driftflow?")
                    .c_str());
  // Only the fields the caller's struct has are written.
  driftflow_options full;
  if (const driftflow_status s =
          guarded(DRIFTFLOW_INTERNAL, nullptr, [&] { full = default_options(); });
      s != DRIFTFLOW_OK)
    return s;
  full.struct_size = size;
  std::memcpy(static_cast<void*>(o), &full, size);
  return DRIFTFLOW_OK;
}

driftflow_status driftflow_options_init(driftflow_options* o) noexcept {
  return driftflow_options_init_size(o, sizeof(driftflow_options));
}

driftflow_status driftflow_compensator_new(const driftflow_options* options,
                                           driftflow_compensator** out) noexcept {
  if (!out) return fail(DRIFTFLOW_INVALID_ARGUMENT, "driftflow_compensator_new: out is NULL");
  *out = nullptr;
  if (!options)
    return fail(DRIFTFLOW_INVALID_ARGUMENT, "driftflow_compensator_new: options is NULL");
  driftflow::CompensatorOptions o;
  driftflow_status read = DRIFTFLOW_OK;
  if (const driftflow_status s =
          guarded(DRIFTFLOW_INTERNAL, nullptr, [&] { read = to_options(*options, o); });
      s != DRIFTFLOW_OK)
    return s;
  if (read != DRIFTFLOW_OK) return read;
  return guarded(DRIFTFLOW_INVALID_ARGUMENT, nullptr, [&] {
    *out = new driftflow_compensator{driftflow::Compensator(o), {}};
  });
}

void driftflow_compensator_free(driftflow_compensator* c) noexcept {
  delete c;
}

driftflow_status driftflow_compensator_push(driftflow_compensator* c, double raw,
                                            double* out) noexcept {
  if (!c || !out)
    return fail(DRIFTFLOW_INVALID_ARGUMENT, "driftflow_compensator_push: a NULL argument", c);
  return guarded(DRIFTFLOW_BAD_DATA, c, [&] { *out = c->compensator.push(raw); });
}

driftflow_status driftflow_compensator_push_many(driftflow_compensator* c, const double* raw,
                                                 double* out, size_t n, size_t* done) noexcept {
  if (done) *done = 0;
  if (!c || ((!raw || !out) && n > 0))
    return fail(DRIFTFLOW_INVALID_ARGUMENT, "driftflow_compensator_push_many: a NULL argument", c);
  size_t i = 0;
  const driftflow_status s = guarded(DRIFTFLOW_BAD_DATA, c, [&] {
    for (; i < n; ++i) out[i] = c->compensator.push(raw[i]);
  });
  if (done) *done = i;
  return s;
}

driftflow_status driftflow_compensator_save(const driftflow_compensator* c, const char* path,
                                            const char* lane) noexcept {
  if (!c || !path)
    return fail(DRIFTFLOW_INVALID_ARGUMENT, "driftflow_compensator_save: a NULL argument", c);
  if (!c->compensator.ready())
    return fail(DRIFTFLOW_NOT_READY, "driftflow_compensator_save: the prior window is not complete",
                c);
  try {
    c->compensator.save(path, lane ? lane : "compensator");
    return DRIFTFLOW_OK;
  } catch (const driftflow::Error& e) {
    return fail(DRIFTFLOW_IO_ERROR, e.what(), c);
  } catch (const std::exception& e) {
    // An output that cannot be written (an empty path, a folder) is the file's, not ours.
    const bool io = driftflow::error_kind(e) == driftflow::ErrorKind::io;
    return fail(io ? DRIFTFLOW_IO_ERROR : DRIFTFLOW_INTERNAL, e.what(), c);
  }
}

driftflow_status driftflow_compensator_load(driftflow_compensator* c, const char* path,
                                            const char* lane) noexcept {
  if (!c || !path)
    return fail(DRIFTFLOW_INVALID_ARGUMENT, "driftflow_compensator_load: a NULL argument", c);
  try {
    c->compensator.load(path, lane ? lane : "compensator");
    return DRIFTFLOW_OK;
  } catch (const driftflow::Error& e) {
    const bool io = driftflow::error_kind(e) == driftflow::ErrorKind::io;
    return fail(io ? DRIFTFLOW_IO_ERROR : DRIFTFLOW_BAD_DATA, e.what(), c);
  } catch (const std::exception& e) {
    return fail(DRIFTFLOW_INTERNAL, e.what(), c);
  }
}

int driftflow_compensator_ready(const driftflow_compensator* c) noexcept {
  return c && c->compensator.ready() ? 1 : 0;
}

uint64_t driftflow_compensator_samples(const driftflow_compensator* c) noexcept {
  return c ? c->compensator.samples() : 0;
}

driftflow_status driftflow_compensator_model(const driftflow_compensator* c,
                                             driftflow_model* out) noexcept {
  if (!c || !out)
    return fail(DRIFTFLOW_INVALID_ARGUMENT, "driftflow_compensator_model: a NULL argument");
  if (!c->compensator.ready())
    return fail(DRIFTFLOW_NOT_READY, "the prior window is not complete yet", c);
  return guarded(DRIFTFLOW_INTERNAL, c, [&] {
    out->tau = c->compensator.tau();
    out->m = c->compensator.m();
    out->l = c->compensator.l();
    out->q = c->compensator.q();
    out->r = c->compensator.r();
  });
}

const char* driftflow_compensator_error(const driftflow_compensator* c) noexcept {
  return c ? c->error.c_str() : "";
}

}  // extern "C"
