#include "py_errors.hpp"

namespace py = pybind11;

namespace driftflow::python {

namespace {

// The classes, made at import and kept for the module's life (never freed: the interpreter
// owns them through the module's attributes).
PyObject* g_error = nullptr;
PyObject* g_data = nullptr;
PyObject* g_argument = nullptr;
PyObject* g_io = nullptr;

PyObject* make_class(py::module_& m, const char* name, const char* doc, py::tuple bases,
                     py::dict attributes = py::dict()) {
  const std::string qualified = std::string("driftflow.") + name;
  PyObject* c = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, bases.ptr(), attributes.ptr());
  if (!c) throw py::error_already_set();
  m.attr(name) = py::handle(c);
  return c;
}

PyObject* class_of(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::argument:
      return g_argument;
    case ErrorKind::io:
      return g_io;
    case ErrorKind::data:
      return g_data;
    case ErrorKind::internal:
      break;
  }
  return g_error;
}

// Sets the Python error (the translator's way) and returns.
void set_error(ErrorKind kind, const std::string& message, std::optional<std::uint64_t> sample,
               py::object report) {
  py::object cls = py::reinterpret_borrow<py::object>(class_of(kind));
  py::object e = cls(message);
  e.attr("sample") = sample ? py::object(py::int_(*sample)) : py::object(py::none());
  e.attr("report") = std::move(report);
  PyErr_SetObject(cls.ptr(), e.ptr());
}

}  // namespace

void raise_error(ErrorKind kind, const std::string& message, std::optional<std::uint64_t> sample,
                 py::object report) {
  set_error(kind, message, sample, std::move(report));
  throw py::error_already_set();
}

void raise_argument(const std::string& message) {
  raise_error(ErrorKind::argument, message);
}

void register_errors(py::module_& m) {
  g_error = make_class(m, "Error",
                       "Every error driftflow raises. Its message is the one line the "
                       "command-line tool prints; .sample is the lane's sample it happened at "
                       "(or None), .report the run's report when a run failed part way (or "
                       "None).",
                       py::make_tuple(py::handle(PyExc_Exception)),
                       // For an error raised without them (by the package's Python code).
                       py::dict(py::arg("sample") = py::none(), py::arg("report") = py::none()));
  const py::handle base(g_error);
  g_data = make_class(m, "DataError",
                      "Data the method cannot use: a non-finite sample inside the prior window, "
                      "a constant or too short prior, a bad row under bad_rows='fail'.",
                      py::make_tuple(base, py::handle(PyExc_ValueError)));
  g_argument = make_class(m, "ArgumentError",
                          "An option out of its range, an unknown option (with the nearest "
                          "name), an array of the wrong shape, a pipeline that does not "
                          "validate.",
                          py::make_tuple(base, py::handle(PyExc_ValueError)));
  g_io = make_class(m, "IOError", "A file or device that cannot be opened, read or written.",
                    py::make_tuple(base, py::handle(PyExc_OSError)));
  // Every C++ exception that reaches Python through the module's functions.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Interrupted&) {
      PyErr_SetNone(PyExc_KeyboardInterrupt);
    } catch (const Error& e) {
      set_error(error_kind(e), e.what(), e.sample(), py::none());
    } catch (const OutputError& e) {
      set_error(ErrorKind::io, e.what(), std::nullopt, py::none());
    }
  });
}

}  // namespace driftflow::python
