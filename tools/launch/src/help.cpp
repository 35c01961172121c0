// airs_launch --help: the launch file's keys, restarts, resume, exit codes.
#include "help.hpp"

namespace airs::launch {

const char* const kLaunchDescription =
    "airs_launch: run a set of AIRS DDS nodes (env_node, short_agent_node, long_agent_node, learner, ...) on this host "
    "from one launch YAML, to the end of the run.";

const char* const kLaunchFooter = R"(
LAUNCH FILE
  launcher:                  read strictly; an unknown key is an error (exit 2)
    domain: 0                DDS domain id (--domain overrides)
    actors: 1                env/agent pairs; per-actor nodes start once per actor (--actors)
    mode: lockstep           lockstep | async, written to env_node.mode (--mode)
    episodes: 2              episodes per actor, written to env_node.episodes (--episodes);
                             default: env_node.episodes, else 2
    start_timeout_s: 60      every node must report "ready" within this
    stop_timeout_s: 30       after RUN_STOP, nodes must exit within this, else SIGTERM
    kill_timeout_s: 5        after SIGTERM, before SIGKILL; also how long a node that reported "failed"
                             may take to exit before it is killed (then a death, as below)
    restart: never           on-failure: a node that dies (non-zero exit but 2 or 3, signal) after RUN_START
                             is started again. An agent alone; for env_node or the learner every node stops and the
                             run resumes from the learner's last checkpoint (checkpoints/learner.yaml),
                             or from the start without one (see RESTARTS below)
    max_restarts: 3          on-failure: restarts allowed over the whole run; one more death fails it
    restart_heartbeat_timeout_s: 15
                             on-failure: a restarted node that has sent no heartbeat within this is
                             killed and started again (one more restart); keep it below env_node's
                             action_timeout_s and start_timeout_s, which wait for the node meanwhile
    runs_dir: runs           parent of the default run directory (relative to the cwd)
    profiles: dds_profiles.xml   Fast DDS XML, relative to the launch file
    security: off            on: DDS-Security (PKI-DH, Access-Permissions, AES-GCM) for every node;
                             each gets RUN/security/<name>.xml, the profiles plus its identity
    certificates: certs      security material, relative to the launch file
                             (scripts/security/make_certs.sh DIR; docs/security.md)
    wait_for_readers: {}     {topic: N}: every env_node reports ready, so RUN_START waits, only once its writer
                             of each topic has matched N readers for 2 s, the run's own included (a learner reads
                             airs/step_outcome): a monitor, recorder or AP's own software that is not a node
                             of the run then sees the first sample. Topics env_node writes: airs/short_state,
                             airs/long_state, airs/step_outcome, airs/long_outcome; N 1 to 1000. Not there
                             within start_timeout_s: the run fails (exit 1), naming the counts (docs/topics.md)
    nodes:                   what to start, in order
      - {name: env_node, per_actor: true, args: []}
        name        node name: the heartbeat's node field, the log name and the build target
        per_actor   true (default): one process per actor, with --actor A
        args        extra arguments, appended
        exe         executable (default <build>/<name>/<name>, where <build> holds tools/launch/airs_launch)
        subcommand  leading argument (default "serve" for env_node, none otherwise)
        pass_actors add --actors N (default true for the learner only)
        nice        0 (default) to 19, added to the launcher's niceness as nice -n does: a node off the
                    step's critical path (a recorder, a monitor) yields shared cores to the env and
                    the agents. A learner with nothing to train lowers its own priority already
                    (learner.nice_when_storing); both add up, to at most 19
  scenario_from: paper.yaml  inline that file's scenario: (relative to the launch file; it may itself have
                             scenario_from:, a chain); a scenario: beside it is merged on top, key by key
  scenario:, physics:, env_node:, short_agent_node:, long_agent_node:, learner:, <node name>:
                             node sections, copied through to config.yaml; scenario, env_node, the agents',
                             learning and learner are parsed by their nodes' parsers before anything starts
                             (a wrong type, range, null or key given twice: exit 2, no run directory)

WHAT HAPPENS
  1. The run directory (--run-dir, default <runs_dir>/<UTC time>_<launch file stem>) gets config.yaml
     (the resolved launch file every node reads) and logs/; a random non-zero 64-bit run id is drawn.
  2. Every node starts as
       EXE [SUBCOMMAND] --config RUN/config.yaml --run-dir RUN --domain D --run-id R [--actor A]
           [--actors N] --profiles XML --wait-start ARGS...
     with stdout and stderr appended to RUN/logs/<name>[_<actor>].out, and AIRS_DDS_PARTICIPANT_ID=N in
     its environment: a participant id (so shared-memory ports) no earlier process of the run had, so a
     restarted node never takes a killed one's ports. Shared-memory files a node leaves in /dev/shm
     (killed, it cannot remove them) are removed when it has ended.
  3. When each has reported "ready" on airs/heartbeat and matched the airs/run_control writer,
     RUN_START is published. A node not ready within start_timeout_s fails the run (named).
  4. Progress on stderr from the env_nodes' heartbeats (airs/heartbeat): episode, steps done out of
     actors x episodes x I x J, reward of the last completed episode, steps/s, ETA. A \r line on a
     terminal, a line every 5 s otherwise; --quiet hides it.
  5. When every env_node has exited 0 (with no env_node: when every node has exited), RUN_STOP is
     published; the others get stop_timeout_s to exit, then SIGTERM, then SIGKILL.
     A node that exits non-zero or dies of a signal first fails the run: one line
       airs_launch: <name> (actor A) failed: exit code N; see <log>
     and the last lines of its log; the other nodes get RUN_STOP and SIGTERM at once, SIGKILL after
     kill_timeout_s. Ctrl-C / SIGTERM to the launcher: the same, then exit 130; a second Ctrl-C
     sends SIGKILL at once. Nodes run in their own process groups and get SIGTERM if the
     launcher dies.
  6. RUN/run.yaml: run id, domain, mode, actors, episodes, start/end time, wall and run seconds,
     steps, steps/s, and per node its pid, exit status and peak RSS (wait4 ru_maxrss, kB), with a total.

RESTARTS (restart: on-failure)
  An agent holds no state of its own: its weights come back (transient-local) from the learner, its
  exploration noise is a function of the step, and env_node sends a pending state again when a new
  reader matches. env_node's and the learner's state is the learner's checkpoint, taken between
  episodes (learner.checkpoint_every_episodes): the metrics files are cut back to it and the episodes
  after it run again, so a lockstep run ends byte-identical to one never interrupted and the
  learner's ledger counts each transition once. A restarted node that has sent no heartbeat on
  airs/heartbeat within restart_heartbeat_timeout_s is killed and counts as one more restart, so a node that
  hangs on its way up is tried again instead of stalling the run. A node whose DDS write has not
  returned for 60 s (Fast DDS 2.9.1 can deadlock a writer) exits 1 by itself. run.yaml lists each
  node's restarts and how its earlier incarnations ended.

RESUME (--resume --run-dir RUN --episodes TOTAL)
  Before anything in RUN is touched (RUN is locked first: a second launcher gets exit 2), the
  learner's checkpoint must verify: checkpoints/learner.yaml (its own CRC-32), learner.ckpt and the
  VAE state store it lists (length and CRC-32), each actor's metrics files (exactly the rows of the
  episodes it holds), and it must be of the same run: the same actor count, mode and configuration
  (a fingerprint of config.yaml without the episode count and the launcher's domain, timeouts and
  restart policy). A refusal is one line naming the file or the key that differs, exit 2, and RUN
  stays byte-identical (docs/resume.md).

EXIT STATUS
  0 the run completed; 1 a node failed or never got ready; 2 bad command line, launch file,
  missing executable, a run directory in use, or a resume refused; 130 interrupted. A node
  exiting 2 rejected its configuration, one exiting 3 found run state it cannot use or write (a
  corrupt or truncated file, a full disk): neither is restarted.
Logging: SPDLOG_LEVEL (e.g. debug); the launcher's own log is also RUN/logs/airs_launch.log.
)";

}  // namespace airs::launch
