#pragma once
/// @file
/// Discrete and abstract state containers, and `State`, the aggregate that
/// update handlers write into.

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "spinner/systems/framework/abstract_value.h"
#include "spinner/systems/framework/continuous_state.h"

namespace spinner::systems {

/// Groups of discrete state variables, each a vector of fixed size.
class DiscreteValues {
 public:
  int num_groups() const { return static_cast<int>(groups_.size()); }
  const Eigen::VectorXd& get_vector(int group = 0) const { return groups_.at(CheckGroup(group)); }
  Eigen::VectorXd& get_mutable_vector(int group = 0) { return groups_.at(CheckGroup(group)); }

  void AddGroup(const Eigen::VectorXd& initial) { groups_.push_back(initial); }
  /// Copies values (sizes must match; allocates nothing).
  void SetFrom(const DiscreteValues& other) {
    for (size_t i = 0; i < groups_.size(); ++i) groups_[i] = other.groups_[i];
  }
  void Swap(DiscreteValues* other) {
    for (size_t i = 0; i < groups_.size(); ++i) groups_[i].swap(other->groups_[i]);
  }

 private:
  int CheckGroup(int group) const {
    if (group < 0 || group >= num_groups()) {
      throw std::out_of_range("DiscreteValues: group " + std::to_string(group) +
                              " does not exist (there are " + std::to_string(num_groups()) + ")");
    }
    return group;
  }
  std::vector<Eigen::VectorXd> groups_;
};

/// Abstract (type-erased) state variables.
class AbstractValues {
 public:
  int size() const { return static_cast<int>(values_.size()); }
  const AbstractValue& get_value(int i) const { return *values_.at(Check(i)); }
  AbstractValue& get_mutable_value(int i) { return *values_.at(Check(i)); }
  void Add(std::unique_ptr<AbstractValue> v) { values_.push_back(std::move(v)); }
  void SetFrom(const AbstractValues& other) {
    for (size_t i = 0; i < values_.size(); ++i) values_[i]->SetFrom(*other.values_[i]);
  }
  void Swap(AbstractValues* other) {
    for (size_t i = 0; i < values_.size(); ++i) values_[i].swap(other->values_[i]);
  }

 private:
  int Check(int i) const {
    if (i < 0 || i >= size()) {
      throw std::out_of_range("AbstractValues: index " + std::to_string(i) +
                              " does not exist (there are " + std::to_string(size()) + ")");
    }
    return i;
  }
  std::vector<std::unique_ptr<AbstractValue>> values_;
};

/// All of one leaf system's state, as seen by an unrestricted update or an
/// initialization handler. Handlers write the *next* state here.
class State {
 public:
  State(ContinuousState* continuous, DiscreteValues* discrete, AbstractValues* abstract)
      : continuous_(continuous), discrete_(discrete), abstract_(abstract) {}
  ContinuousState& get_mutable_continuous_state() { return *continuous_; }
  const ContinuousState& get_continuous_state() const { return *continuous_; }
  DiscreteValues& get_mutable_discrete_state() { return *discrete_; }
  Eigen::VectorXd& get_mutable_discrete_state(int group) { return discrete_->get_mutable_vector(group); }
  const DiscreteValues& get_discrete_state() const { return *discrete_; }
  template <class T>
  T& get_mutable_abstract_state(int i) { return abstract_->get_mutable_value(i).get_mutable_value<T>(); }
  AbstractValues& get_mutable_abstract_state() { return *abstract_; }

 private:
  ContinuousState* continuous_;
  DiscreteValues* discrete_;
  AbstractValues* abstract_;
};

}  // namespace spinner::systems
