# tumbler::material — fit the material (friction, restitution) to an experiment: a design of DEM
# runs of the matched scene (a full factorial or NLopt's BOBYQA / Nelder-Mead choosing them), the
# report's observables in each, a quadratic surrogate, chi2 intervals.
# A repose angle measured on photos is measured on each run's end-on pictures too (render, imaging).
tumbler_library(material SOURCES
  src/estimate.cpp
  src/fit_material.cpp
  src/fit_output.cpp
  src/image_repose.cpp
  src/search.cpp
  src/surrogate.cpp
  src/vary.cpp
)
target_link_libraries(tumbler_material PUBLIC tumbler::core tumbler::sim tumbler::report Eigen3::Eigen
  nlohmann_json::nlohmann_json PRIVATE tumbler::render tumbler::imaging PkgConfig::NLOPT fmt::fmt PkgConfig::TOMLPP Boost::boost)
