#pragma once
// Every subcommand's attach function; the table that registers them is in main.cpp.
#include <string>

#include "command.h"

namespace tumbler::app {

Action AttachGeometry(CLI::App& cmd, const GlobalFlags& flags);     // commands/geometry.cpp
Action AttachInfo(CLI::App& cmd, const GlobalFlags& flags);         // commands/info.cpp
Action AttachFit(CLI::App& cmd, const GlobalFlags& flags);          // commands/fit.cpp
Action AttachCompare(CLI::App& cmd, const GlobalFlags& flags);      // commands/compare.cpp
Action AttachSim(CLI::App& cmd, const GlobalFlags& flags);          // commands/sim.cpp
Action AttachExport(CLI::App& cmd, const GlobalFlags& flags);       // commands/export.cpp
Action AttachImport(CLI::App& cmd, const GlobalFlags& flags);       // commands/import.cpp
Action AttachTrack(CLI::App& cmd, const GlobalFlags& flags);        // commands/track.cpp
Action AttachCalibrate(CLI::App& cmd, const GlobalFlags& flags);    // commands/calibrate.cpp
Action AttachBand(CLI::App& cmd, const GlobalFlags& flags);         // commands/band.cpp
Action AttachSection(CLI::App& cmd, const GlobalFlags& flags);      // commands/section.cpp
Action AttachRender(CLI::App& cmd, const GlobalFlags& flags);       // commands/render.cpp
Action AttachRepose(CLI::App& cmd, const GlobalFlags& flags);       // commands/repose.cpp
Action AttachObserve(CLI::App& cmd, const GlobalFlags& flags);      // commands/observe.cpp
Action AttachDrift(CLI::App& cmd, const GlobalFlags& flags);        // commands/drift.cpp
Action AttachTrajectory(CLI::App& cmd, const GlobalFlags& flags);   // commands/trajectory.cpp
Action AttachFitMaterial(CLI::App& cmd, const GlobalFlags& flags);  // commands/fit_material.cpp

// In `tumbler` (no OpenCV), the imaging commands' entry: the sub-app takes every argument as is
// and the action re-runs the whole command line in `tumbler-vision` beside /proc/self/exe
// (execv: same stdout, stderr and exit code): flags.command_line. vision_forward.cpp.
Action AttachInVision(CLI::App& cmd, const GlobalFlags& flags);

// In `tumbler-vision`, first thing: "" when it runs on its own or was handed the command line by
// the `tumbler` of its own build (same commit); otherwise the one-line error naming both commits (a
// `tumbler` copied or installed beside an older tumbler-vision would run old imaging code without
// a word). vision_forward.cpp.
std::string HandOverMismatch();

}  // namespace tumbler::app
