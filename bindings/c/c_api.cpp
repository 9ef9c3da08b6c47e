// The C API (driftflow/driftflow.h) over driftflow::Compensator: every exception is caught here
// and turned into a status and a message.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <new>
#include <string>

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

driftflow_status to_options(const driftflow_options& o, driftflow::CompensatorOptions& out) {
  // A struct that driftflow_options_init did not fill, or one of a layout this library does
  // not know. 0.1.0's struct ends at rest_hold: a program built against it gets the defaults
  // of the later fields.
  if (o.struct_size != sizeof(driftflow_options) && o.struct_size != kV1Size)
    return fail(DRIFTFLOW_INVALID_ARGUMENT,
                "options: struct_size is not the size of a driftflow_options this library knows; "
                "fill the struct with driftflow_options_init first");
  const bool v2 = o.struct_size >= sizeof(driftflow_options);
  auto in_range = [](int v, int n) { return v >= 0 && v < n; };
  if (!in_range(o.method, 2)) return fail(DRIFTFLOW_INVALID_ARGUMENT, "method: not 0 or 1");
  if (!in_range(o.transition, 2))
    return fail(DRIFTFLOW_INVALID_ARGUMENT, "transition: not 0 (paper) or 1 (local_linear)");
  if (!in_range(o.adaptive, 4))
    return fail(DRIFTFLOW_INVALID_ARGUMENT,
                "adaptive: not 0 (none), 1 (sage_husa), 2 (motion) or 3 (rest_level)");
  if (!in_range(o.clip_apply, 2))
    return fail(DRIFTFLOW_INVALID_ARGUMENT, "clip_apply: not 0 (prior) or 1 (stream)");
  out = driftflow::CompensatorOptions{};
  out.method = static_cast<driftflow::Method>(o.method);
  out.n_min = o.n_min;
  out.n_max = o.n_max;
  out.tau = o.tau;
  out.m = o.m;
  out.l = o.l;
  out.transition = static_cast<driftflow::Transition>(o.transition);
  out.adaptive = static_cast<driftflow::Adaptive>(o.adaptive);
  out.clip_apply = static_cast<driftflow::ClipApply>(o.clip_apply);
  out.q = o.q;
  out.r = o.r;
  out.motion_gate = o.motion_gate;
  out.rest_hold = o.rest_hold;
  if (v2) {
    if (!in_range(o.tau_rule, 2)) return fail(DRIFTFLOW_INVALID_ARGUMENT, "tau_rule: not 0 or 1");
    if (!in_range(o.m_rule, 2)) return fail(DRIFTFLOW_INVALID_ARGUMENT, "m_rule: not 0 or 1");
    if (!in_range(o.search, 3)) return fail(DRIFTFLOW_INVALID_ARGUMENT, "search: not 0, 1 or 2");
    out.p0 = o.p0;
    out.k_sigma = o.k_sigma;
    out.t_max = o.t_max;
    out.tau_rule = static_cast<driftflow::TauRule>(o.tau_rule);
    out.m_rule = static_cast<driftflow::MRule>(o.m_rule);
    out.m_max = o.m_max;
    out.theiler = o.theiler;
    out.search = static_cast<driftflow::NeighbourSearch>(o.search);
    out.ridge = o.ridge;
    out.fading_factor = o.fading_factor;
    out.r_bound = o.r_bound;
    out.min_rate = o.min_rate;
  }
  return DRIFTFLOW_OK;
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
  const driftflow::CompensatorOptions d;
  full.struct_size = size;
  full.method = static_cast<int>(d.method);
  full.n_min = d.n_min;
  full.n_max = d.n_max;
  full.tau = d.tau;
  full.m = d.m;
  full.l = d.l;
  full.transition = static_cast<int>(d.transition);
  full.adaptive = adaptive_index(d.adaptive.str());
  full.clip_apply = static_cast<int>(d.clip_apply);
  full.q = d.q;
  full.r = d.r;
  full.motion_gate = d.motion_gate;
  full.rest_hold = d.rest_hold;
  full.p0 = d.p0;
  full.k_sigma = d.k_sigma;
  full.t_max = d.t_max;
  full.tau_rule = static_cast<int>(d.tau_rule);
  full.m_rule = static_cast<int>(d.m_rule);
  full.m_max = d.m_max;
  full.theiler = d.theiler;
  full.search = static_cast<int>(d.search);
  full.ridge = d.ridge;
  full.fading_factor = d.fading_factor;
  full.r_bound = d.r_bound;
  full.min_rate = d.min_rate;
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
  if (const driftflow_status s = to_options(*options, o); s != DRIFTFLOW_OK) return s;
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
