// Tests of LeafSystem declarations, Context storage, ports and caching.
#include "spinner/systems/framework/leaf_system.h"
#include "tests/test_utilities/expect_message.h"

#include <string>

#include <gtest/gtest.h>

namespace spinner::systems {
namespace {

struct Tag {
  int id = 0;
};

// y = p * u + z (z continuous, zdot = -z), counts output evaluations.
class Probe final : public LeafSystem {
 public:
  Probe() {
    set_name("probe");
    DeclareVectorInputPort("u", 2);
    DeclareAbstractInputPort<Tag>("tag");
    DeclareContinuousState(Eigen::Vector3d(1.0, 2.0, 3.0), 1, 1, 1);
    group_ = DeclareDiscreteState(Eigen::Vector2d(4.0, 5.0));
    abstract_ = DeclareAbstractState<std::string>("hello");
    param_ = DeclareNumericParameter(Eigen::VectorXd::Constant(1, 3.0));
    DeclareVectorOutputPort("y", 2, &Probe::CalcY);
    DeclareVectorOutputPort("x", 3, &Probe::CalcX, OutputDependence::kStateOnly);
    DeclareAbstractOutputPort("tag_out", &Probe::CalcTag, Tag{7});
  }
  int group() const { return group_; }
  int abstract_index() const { return abstract_; }
  int param() const { return param_; }
  mutable int y_evals = 0;

 private:
  void CalcY(const Context& c, Eigen::VectorXd* y) const {
    ++y_evals;
    *y = c.get_numeric_parameter(param_)[0] * get_input_port(0).Eval(c);
  }
  void CalcX(const Context& c, Eigen::VectorXd* x) const { *x = c.get_continuous_state_vector(); }
  void CalcTag(const Context& c, Tag* t) const { t->id = get_input_port(1).Eval<Tag>(c).id + 1; }
  void DoCalcTimeDerivatives(const Context& c, ContinuousState* d) const override {
    d->get_mutable_vector() = -c.get_continuous_state_vector();
  }
  int group_, abstract_, param_;
};

TEST(LeafSystemTest, DeclaresPortsAndState) {
  Probe p;
  EXPECT_EQ(p.num_input_ports(), 2);
  EXPECT_EQ(p.num_output_ports(), 3);
  EXPECT_EQ(p.GetInputPort("u").size(), 2);
  EXPECT_EQ(p.GetInputPort("tag").get_data_type(), PortDataType::kAbstract);
  EXPECT_EQ(p.num_continuous_states(), 3);
  auto context = p.CreateDefaultContext();
  const ContinuousState& x = context->get_continuous_state();
  EXPECT_EQ(x.num_q(), 1);
  EXPECT_EQ(x.num_v(), 1);
  EXPECT_EQ(x.num_z(), 1);
  EXPECT_EQ(x.get_v()[0], 2.0);
  EXPECT_EQ(context->get_discrete_state(p.group())[1], 5.0);
  EXPECT_EQ(context->get_abstract_state<std::string>(p.abstract_index()), "hello");
  EXPECT_EQ(context->get_numeric_parameter(p.param())[0], 3.0);
}

TEST(LeafSystemTest, FeedthroughIsDeclared) {
  Probe p;
  EXPECT_TRUE(p.HasDirectFeedthrough(0, 0));
  EXPECT_FALSE(p.HasDirectFeedthrough(0, 1));
  EXPECT_TRUE(p.HasDirectFeedthrough(1, 2));
}

TEST(LeafSystemTest, EvalPullsAndCaches) {
  Probe p;
  auto context = p.CreateDefaultContext();
  p.GetInputPort("u").FixValue(context.get(), Eigen::Vector2d(1.0, -2.0));
  p.GetInputPort("tag").FixValue(context.get(), Tag{41});
  EXPECT_EQ(p.GetOutputPort("y").Eval(*context), Eigen::Vector2d(3.0, -6.0));
  EXPECT_EQ(p.GetOutputPort("y").Eval(*context), Eigen::Vector2d(3.0, -6.0));
  EXPECT_EQ(p.y_evals, 1);  // cached
  EXPECT_EQ(p.GetOutputPort("tag_out").Eval<Tag>(*context).id, 42);
  // Any mutation invalidates: parameters, inputs, time, state.
  context->get_mutable_numeric_parameter(p.param())[0] = 10.0;
  EXPECT_EQ(p.GetOutputPort("y").Eval(*context), Eigen::Vector2d(10.0, -20.0));
  p.GetInputPort("u").FixValue(context.get(), Eigen::Vector2d(1.0, 1.0));
  EXPECT_EQ(p.GetOutputPort("y").Eval(*context), Eigen::Vector2d(10.0, 10.0));
  EXPECT_EQ(p.y_evals, 3);
  context->SetTime(1.0);
  p.GetOutputPort("y").Eval(*context);
  EXPECT_EQ(p.y_evals, 4);
  context->get_mutable_continuous_state_vector()[0] = 9.0;
  EXPECT_EQ(p.GetOutputPort("x").Eval(*context)[0], 9.0);
}

TEST(LeafSystemTest, DerivativesAndNonFiniteCheck) {
  Probe p;
  auto context = p.CreateDefaultContext();
  Eigen::VectorXd xdot(3);
  ContinuousState d(xdot.data(), 1, 1, 1);
  p.CalcTimeDerivatives(*context, &d);
  EXPECT_EQ(xdot, Eigen::Vector3d(-1.0, -2.0, -3.0));
  context->get_mutable_continuous_state().get_mutable_v()[0] = std::nan("");
  context->SetTime(0.25);
  EXPECT_MESSAGE(p.CalcTimeDerivatives(*context, &d), "continuous state 1", "v[0]", "'::probe'",
                 "nan", "t = 0.25");
}

TEST(LeafSystemTest, PortErrorsNameEverything) {
  Probe p;
  auto context = p.CreateDefaultContext();
  EXPECT_MESSAGE(p.get_input_port(5), "'::probe'", "no input port 5", "u, tag");
  EXPECT_MESSAGE(p.GetOutputPort("z"), "no output port named 'z'", "y, x, tag_out");
  EXPECT_MESSAGE(p.GetInputPort("u").FixValue(context.get(), Eigen::Vector3d::Zero().eval()),
                 "input port 'u'", "expects size 2", "size 3");
  EXPECT_MESSAGE(p.GetInputPort("tag").FixValue(context.get(), 3.0), "input port 'tag'",
                 "spinner::systems::(anonymous namespace)::Tag", "double");
  EXPECT_MESSAGE(p.GetInputPort("u").Eval(*context), "input port 'u'",
                 "neither connected nor fixed");
  EXPECT_MESSAGE(p.GetInputPort("tag").Eval(*context), "Eval<T>");
  p.GetInputPort("tag").FixValue(context.get(), Tag{1});
  EXPECT_MESSAGE(p.GetInputPort("tag").Eval<double>(*context), "requested a value of type double",
                 "Tag");
  Probe other;
  EXPECT_MESSAGE(other.GetOutputPort("x").Eval(*context), "was given a context of system");
}

TEST(LeafSystemTest, DeclarationErrors) {
  class Bad : public LeafSystem {
   public:
    explicit Bad(int which) {
      set_name("bad");
      if (which == 0) {
        DeclareVectorInputPort("u", 1);
        DeclareVectorInputPort("u", 1);
      } else if (which == 1) {
        DeclarePeriodicPublishEvent(0.0, 0.0, [](const Context&) {});
      } else if (which == 2) {
        DeclareContinuousState(Eigen::VectorXd::Zero(2), 1, 0, 0);
      } else {
        DeclarePeriodicDiscreteUpdateEvent(0.1, -1.0, [](const Context&, DiscreteValues*) {});
      }
    }
  };
  EXPECT_MESSAGE(Bad(0), "'::bad'", "already has an input port named 'u'");
  EXPECT_MESSAGE(Bad(1), "'::bad'", "period must be positive");
  EXPECT_MESSAGE(Bad(2), "'::bad'", "needs an initial vector of size 1", "got 2");
  EXPECT_MESSAGE(Bad(3), "'::bad'", "offset must be >= 0");
}

TEST(AbstractValueTest, TypeChecked) {
  auto v = AbstractValue::Make<int>(3);
  EXPECT_EQ(v->get_value<int>(), 3);
  EXPECT_MESSAGE(v->get_value<double>(), "requested a value of type double", "holds a int");
  auto clone = v->Clone();
  clone->set_value<int>(4);
  v->SetFrom(*clone);
  EXPECT_EQ(v->get_value<int>(), 4);
  EXPECT_EQ(NiceTypeName(typeid(Eigen::VectorXd)), "Eigen::VectorXd");
}

}  // namespace
}  // namespace spinner::systems
