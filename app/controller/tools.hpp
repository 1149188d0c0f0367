// exotune-controller entry points. Each returns the process exit status:
//   0 ok, 1 failed (I/O; a message on stderr), 2 bad usage or bad input
//   (a decoder returns 2 when any line or byte stretch was rejected, after printing
//   everything it could decode).
#pragma once

namespace exotune::controller_cli {

int RunCanEncode(int argc, char** argv);  // can_tools.cpp
int RunCanDecode(int argc, char** argv);  // can_tools.cpp
int RunMipDecode(int argc, char** argv);  // mip_tools.cpp
int RunSimRig(int argc, char** argv);     // sim_rig_tool.cpp
int RunDaemon(int argc, char** argv);     // daemon.cpp (argv[0] is the program name)

}  // namespace exotune::controller_cli
