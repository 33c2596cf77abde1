#pragma once
/// The exit status of every armada executable (armada and every armada-* service), one
/// meaning each, so that a script can tell what happened from it alone. Listed in
/// docs/architecture.md and in `armada --help`.
namespace armada {

enum class exit_status : int {
  ok = 0,          ///< done; a lockstep run exact (a scheduled crash included); no follower diverged
  failed = 1,      ///< a service failed, or the command could not do its work (a full disk, an unreadable recording; validate: a check failed)
  usage = 2,       ///< bad command line or bad input: an unknown flag, a refused scenario, a missing file
  not_exact = 3,   ///< a lockstep run completed but is not exact (summary.json run.exact false)
  incomplete = 4,  ///< the run stopped before its end without a signal (what was recorded is kept)
  diverged = 5,    ///< the run completed (exact, in lockstep), but a follower diverged (summary.json run.diverged)
};

[[nodiscard]] constexpr int code(exit_status s) noexcept { return static_cast<int>(s); }
/// 128 + N: stopped by signal N (SIGINT 130, SIGTERM 143); what was recorded is kept.
[[nodiscard]] constexpr int signalled(int sig) noexcept { return 128 + sig; }
/// Not an exit of armada: a service process that died by its crash schedule
/// (faults.crashes) exits with it, and `armada run` restarts it.
inline constexpr int scheduled_crash_status = 86;

/// The text `armada --help` and the docs give for the codes.
inline constexpr const char* exit_status_help =
    "Exit status: 0 ok (a lockstep run exact), 1 failed (a service failed, or a check failed), 2 bad command line or "
    "input, 3 a lockstep run not exact, 4 a run stopped before its end, 5 a follower diverged (simulate, run, launch), 128 + N "
    "stopped by signal N.";

}  // namespace armada
