# vehicle/: what every SPINNER block agrees on about the vehicle -- the layout of its 13-element
# body state (body_state.h) and the model of Eqs. 1-5 the flight software believes
# (vehicle_model.h). Pure Eigen, so that the physics, the sensors, the estimators, the planning
# and the controllers can all depend on it.
spinner_library(NAME spinner_vehicle SOURCES vehicle_model.cc DEPS Eigen3::Eigen)
