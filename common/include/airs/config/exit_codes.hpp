// The exit codes of every program of the project, and what the launcher's
// restart policy (`launcher.restart: on-failure`) makes of a node's code.
//
// A node says by its exit code whether starting it again could help: 1 is a
// failure a restart may cure (a crash, a lost peer, a timeout); 2 and 3 are
// deterministic, the same inputs fail the same way, so the launcher fails the
// run at once instead of restarting it into the same error. Header-only
// constants.
#pragma once

namespace airs::config {

inline constexpr int kExitOk = 0;
// Failed; a restart may help.
inline constexpr int kExitFailed = 1;
// A bad command line or configuration (ConfigError): never restarted.
inline constexpr int kExitUsage = 2;
// Run state that cannot be used or written (state::StateError: a corrupt or
// truncated state file, a full disk): never restarted.
inline constexpr int kExitNoRestart = 3;
// Stopped by SIGINT or SIGTERM.
inline constexpr int kExitInterrupted = 130;

}  // namespace airs::config
