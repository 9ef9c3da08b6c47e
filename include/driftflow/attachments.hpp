// Typed values that the stages of one lane publish on its LaneModel for later stages and the
// report: at most one value per type, found by its type (model.find<CcResult>()). A stage that
// brings a new algorithm publishes its own types the same way; this header knows none of them,
// so the stage interface includes no algorithm (after GNU Radio 4's property maps, typed here
// rather than keyed by strings so that a reader gets the type it asked for or nothing).
//
// Types are told apart by std::type_index, which compares the mangled names: a type published
// by a plugin and read by the library (or the other way round) is the same type when both were
// built from the same header.
//
// Threading: not synchronised; the stages of one lane use it one after the other (see
// stage.hpp). Lifetime: an owned value lives as long as the attachments; a lent object is the
// lender's, who must outlive every reader or call drop_lent() before it dies.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <typeindex>
#include <typeinfo>
#include <utility>

#include <driftflow/export.h>

DRIFTFLOW_API_BEGIN

namespace driftflow {

class Attachments {
 public:
  // Owns `value`, replacing any earlier value of its type. Returns the stored value.
  template <class T>
  T& put(T value) {
    auto owned = std::make_shared<T>(std::move(value));
    T& stored = *owned;
    slots_[typeid(T)] = Slot{std::move(owned), false};
    return stored;
  }
  // Publishes an object that the caller keeps owning (a stage's filter, read by the report)
  // without copying it.
  template <class T>
  void lend(const T& object) {
    // The aliasing constructor with an empty owner: a pointer that owns nothing.
    slots_[typeid(T)] =
        Slot{std::shared_ptr<void>(std::shared_ptr<void>(), const_cast<T*>(&object)), true};
  }
  // The value of type T, or null when no stage published one.
  template <class T>
  const T* find() const {
    const auto it = slots_.find(typeid(T));
    return it == slots_.end() ? nullptr : static_cast<const T*>(it->second.value.get());
  }
  // The value of type T; throws driftflow::Error naming the type when no stage published one.
  template <class T>
  const T& get() const {
    if (const T* v = find<T>()) return *v;
    throw_missing(typeid(T));
  }
  // Moves an owned value out and removes it: a stage taking over what an earlier one built.
  // Empty when there is none, or when it is lent (a lent object cannot be taken).
  template <class T>
  std::optional<T> take() {
    const auto it = slots_.find(typeid(T));
    if (it == slots_.end() || it->second.lent) return std::nullopt;
    std::optional<T> out(std::move(*static_cast<T*>(it->second.value.get())));
    slots_.erase(it);
    return out;
  }
  template <class T>
  bool has() const {
    return find<T>() != nullptr;
  }
  // Forgets every lent object: called when the stages that lent them die.
  void drop_lent();

 private:
  struct Slot {
    std::shared_ptr<void> value;
    bool lent = false;
  };
  [[noreturn]] static void throw_missing(const std::type_info& type);
  std::map<std::type_index, Slot> slots_;
};

// A readable name of a type ("driftflow::CcResult"), for messages.
std::string type_name(const std::type_info& type);

}  // namespace driftflow

DRIFTFLOW_API_END
