// driftflow.Compensator: driftflow::Compensator for Python, one gyro axis sample by sample.
#include <mutex>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>
#include <sstream>

#include <driftflow/compensator.hpp>

#include "py_errors.hpp"
#include "py_modules.hpp"
#include "py_options.hpp"

namespace py = pybind11;

namespace driftflow::python {

namespace {

// The Compensator and a lock: push_many() runs without the GIL, so two Python threads could
// reach one compensator at once; the second is refused, not raced.
class PyCompensator {
 public:
  explicit PyCompensator(const CompensatorOptions& o) : c_(o) {}

  double push(double x) {
    Busy busy(*this);
    return c_.push(x);
  }

  py::array_t<double> push_many(
      const py::array_t<double, py::array::c_style | py::array::forcecast>& x) {
    if (x.ndim() != 1) {
      raise_argument("push_many: expected a 1-D array of samples, got " + std::to_string(x.ndim()) +
                     " dimensions");
    }
    const auto n = static_cast<std::size_t>(x.shape(0));
    py::array_t<double> out(static_cast<py::ssize_t>(n));
    const double* in = x.data();
    double* o = out.mutable_data();
    {
      Busy busy(*this);
      py::gil_scoped_release release;
      for (std::size_t i = 0; i < n; ++i) o[i] = c_.push(in[i]);
    }
    return out;
  }

  // Saved models (docs/MODELS.md); errors become driftflow.Error subclasses by their kind.
  // A str or an os.PathLike (pathlib.Path), as run() and plot= take.
  void save(const std::filesystem::path& file, const std::string& lane) {
    Busy busy(*this);
    c_.save(file, lane);
  }
  void load(const std::filesystem::path& file, const std::string& lane) {
    Busy busy(*this);
    c_.load(file, lane);
  }

  const Compensator& get() const { return c_; }

 private:
  struct Busy {
    explicit Busy(PyCompensator& c) : lock(c.mu_, std::try_to_lock) {
      if (!lock.owns_lock()) {
        raise_argument("this Compensator is in use by another thread: give each thread its own");
      }
    }
    std::unique_lock<std::mutex> lock;
  };

  Compensator c_;
  std::mutex mu_;
};

py::object or_none(bool ready, double v) {
  return ready ? py::object(py::float_(v)) : py::object(py::none());
}
py::object or_none(bool ready, int v) {
  return ready ? py::object(py::int_(v)) : py::object(py::none());
}

py::dict model_dict(const Compensator& c) {
  py::dict d;
  d["ready"] = c.ready();
  d["method"] = std::string(choice_name(compensator_params::method, c.options().method));
  d["samples"] = c.samples();
  d["nonfinite"] = c.nonfinite();
  if (!c.ready()) return d;
  d["tau"] = c.tau();
  d["m"] = c.m();
  d["l"] = c.l();
  d["q"] = c.q();
  d["r"] = c.r();
  d["q_r_unit"] =
      c.options().method == Method::akf_psr ? "normalised units squared" : "input units squared";
  if (const OutlierClip* clip = c.clip()) {
    d["clip"] = py::dict(py::arg("mean") = clip->mean(), py::arg("std") = clip->std_dev(),
                         py::arg("lower") = clip->lower(), py::arg("upper") = clip->upper());
  }
  if (const Normaliser* n = c.normaliser()) {
    d["normaliser"] =
        py::dict(py::arg("lo") = n->lo(), py::arg("hi") = n->hi(), py::arg("scale") = n->scale());
  }
  if (const CcResult* cc = c.cc()) {
    d["cc"] = py::dict(py::arg("tau") = cc->tau, py::arg("tau_w") = cc->tau_w, py::arg("m") = cc->m,
                       py::arg("m_unclamped") = cc->m_unclamped,
                       py::arg("t_max") = cc->options.t_max, py::arg("warnings") = cc->warnings);
  }
  if (const Ar1Kalman* a = c.ar1()) {
    d["ar1"] = py::dict(py::arg("phi") = a->fit().phi, py::arg("w") = a->fit().w,
                        py::arg("mean") = a->fit().mean, py::arg("variance") = a->fit().variance);
  }
  if (const LaneModel* m = c.model()) d["figures"] = m->figures;
  return d;
}

std::string repr(const Compensator& c) {
  std::ostringstream o;
  o << "driftflow.Compensator(" << describe_method(c.options()) << ", n_min=" << c.options().n_min
    << ", samples=" << c.samples();
  if (c.ready()) {
    o << ", ready: tau=" << c.tau() << ", m=" << c.m() << ", l=" << c.l();
  } else {
    o << ", collecting the prior window";
  }
  return o.str() + ")";
}

}  // namespace

void register_compensator(py::module_& m) {
  py::class_<PyCompensator>(m, "Compensator", R"doc(
One gyro axis compensated sample by sample with AKF-PSR (or its AR(1) Kalman baseline).

The first n_min samples are the prior window: push() returns them unchanged, and the push that
completes it fits the model (3-sigma clip, normalisation, the C-C estimate of tau and m unless
given, the noise levels). Every later push returns the compensated value. The options are the
keyword arguments of `driftflow filter` with '_' for '-' (driftflow.stages() lists them with
their ranges): Compensator(n_min=2000, adaptive="none", transition="paper").

A Compensator is used by one thread at a time; separate compensators share nothing.
)doc")
      .def(py::init([](const py::kwargs& kwargs) {
             return std::make_unique<PyCompensator>(compensator_options(kwargs));
           }),
           "Compensator(**options): every option checked, as driftflow_compensator_new does; an "
           "unknown name or a value out of range raises driftflow.ArgumentError.")
      .def("push", &PyCompensator::push, py::arg("x"),
           "One raw sample in, in the input's units; the raw value during the prior window, "
           "else the compensated one (NaN for a non-finite sample after the prior window). "
           "Raises driftflow.DataError for a non-finite sample inside the prior window, a "
           "prior the method cannot use, or an output that runs away (the filter diverged); "
           "after that every push raises the same error.")
      .def("push_many", &PyCompensator::push_many, py::arg("x"),
           "push() for each sample of a 1-D array, in order, without the GIL; returns a new "
           "float64 array of the outputs. A float64 array that is C-contiguous is read in "
           "place.")
      .def_property_readonly(
          "ready", [](const PyCompensator& c) { return c.get().ready(); },
          "True once the prior window is complete and the model is fitted.")
      .def_property_readonly(
          "tau", [](const PyCompensator& c) { return or_none(c.get().ready(), c.get().tau()); },
          "The lag of the phase space (None before ready; 0 for ar1_kf).")
      .def_property_readonly(
          "m", [](const PyCompensator& c) { return or_none(c.get().ready(), c.get().m()); },
          "The embedding dimension (None before ready; 0 for ar1_kf).")
      .def_property_readonly(
          "l", [](const PyCompensator& c) { return or_none(c.get().ready(), c.get().l()); },
          "The number of neighbours (None before ready; 0 for ar1_kf).")
      .def_property_readonly(
          "q", [](const PyCompensator& c) { return or_none(c.get().ready(), c.get().q()); },
          "The process noise (None before ready): in normalised units squared for akf_psr, "
          "in input units squared for ar1_kf.")
      .def_property_readonly(
          "r", [](const PyCompensator& c) { return or_none(c.get().ready(), c.get().r()); },
          "The measurement noise (None before ready), in the units of q.")
      .def_property_readonly(
          "samples", [](const PyCompensator& c) { return c.get().samples(); },
          "Samples pushed so far.")
      .def_property_readonly(
          "nonfinite", [](const PyCompensator& c) { return c.get().nonfinite(); },
          "Non-finite samples pushed after the prior window.")
      .def_property_readonly(
          "options", [](const PyCompensator& c) { return options_dict(c.get().options()); },
          "Every option by its declared name, choices by name, a special value as 'auto': "
          "Compensator(**c.options) makes the same configuration.")
      .def(
          "model", [](const PyCompensator& c) { return model_dict(c.get()); },
          "What the compensator fitted on its prior window: tau, m, l, q, r, the clip, the "
          "normaliser, the C-C estimate, the AR(1) fit and the stages' figures (only ready, "
          "method, samples and nonfinite before ready).")
      .def("save", &PyCompensator::save, py::arg("path"), py::arg("lane") = "compensator",
           "Writes the fitted model to path, atomically (docs/MODELS.md); raises "
           "ArgumentError before the prior window is complete.")
      .def("load", &PyCompensator::load, py::arg("path"), py::arg("lane") = "compensator",
           "Before the first push: fits on the saved window, so that the first push is "
           "compensated as if that window had been pushed. Raises DataError for a model of "
           "another version, lane or options, saying which.")
      .def("__repr__", [](const PyCompensator& c) { return repr(c.get()); });
}

}  // namespace driftflow::python
