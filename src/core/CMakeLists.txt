msvio_add_module(NAME core
  SOURCES params.cpp logging.cpp
  DEPS Eigen3::Eigen fmt::fmt spdlog::spdlog)
