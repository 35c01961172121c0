<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS 2.9 profiles of the AIRS/DISCO-jamming service.

  Participants: all traffic stays on this host, over UDPv4 restricted to
  127.0.0.1. Shared memory is opt-in (airs_participant_shm, about 5 % more
  model-based steps/s, results/service_speed.md): Fast DDS 2.9.1's
  shared-memory transport can split a live reader from its writers for good.
  When a starved or killed listener's port is judged dead, a writer removes
  the port and makes a new one while the reader still listens on the old one
  (seen in CI: a restarted agent waited 60 s for weights that the learner
  wrote 61 times, while env_node's states still reached it; at will with
  `system.faults.agent_kills` on a 512 KiB segment). Over UDP nothing outlives
  a process. Multi-host profiles live in dds_profiles_multihost.xml and are
  opt-in.

  Endpoints (see docs/topics.md for who uses which):
    airs_reliable   states, actions, outcomes, run control. RELIABLE, VOLATILE,
                    KEEP_ALL: a lost or overwritten sample would change a
                    lockstep run or its record, so nothing is dropped; resource limits cap
                    memory if a reader stalls (the writer then blocks up to
                    max_blocking_time).
    airs_step       readers of states (agents) and actions (env_node) only:
                    BEST_EFFORT, KEEP_ALL, against the RELIABLE writers; the
                    nodes repair a lost state or action (written again).
    airs_weights    policy weights. RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1: a
                    late or restarted agent gets the newest weights at once.
                    With learning.policy_lag L > 0 the learner and the agents
                    raise the depth to L + 1 in code: a lagging state asks for
                    one of the last L + 1 versions.
    airs_heartbeat  heartbeats. BEST_EFFORT, VOLATILE, KEEP_LAST 1: only the
                    newest counters matter and a lost one is replaced a second
                    later.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>airs_shm</transport_id>
        <type>SHM</type>
        <segment_size>8388608</segment_size>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>airs_udp_loopback</transport_id>
        <type>UDPv4</type>
        <!-- 4 MiB socket buffers (the kernel caps them at net.core.rmem_max and
             wmem_max): a receiver that is slow to run, such as a learner that
             lowers its priority, must not overflow the 208 KiB default with
             15 kB samples, or every loss is a reliable repair. -->
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="airs_participant" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>airs_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- The default's transport under its own name, for measurements that
         compare transports (scripts/measure_service.sh). -->
    <participant profile_name="airs_participant_udp">
      <rtps>
        <userTransports>
          <transport_id>airs_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- Shared memory plus UDP loopback (opt-in: every node's
         participant-profile option set to airs_participant_shm):
         see the note at the top of this file before using it where nodes may
         be killed or starved of CPU. -->
    <participant profile_name="airs_participant_shm">
      <rtps>
        <userTransports>
          <transport_id>airs_shm</transport_id>
          <transport_id>airs_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>2</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- Data sharing is OFF in every endpoint profile: Fast DDS 2.9 turns it on
         by itself between processes of one host (the IDL types are bounded),
         and a process killed while it held a data-sharing segment's
         interprocess mutex made its reader throw
         "Interprocess mutex timeout when locking" from a Fast DDS thread and
         abort (seen: env_node, when system.faults.agent_kills SIGKILLed an
         agent). Samples take the participant's transports instead. -->
    <data_writer profile_name="airs_reliable">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>4096</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>4096</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>5</sec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="airs_reliable">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>4096</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>4096</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
    <!-- Readers on a step's critical path: the agents' state readers and the
         env's action readers. BEST_EFFORT against the RELIABLE writers above:
         a reliable reader makes the state -> action round trip on this host
         much slower (bench/dds_ping, docs/topics.md), and every other reader of the same writers
         (learner, recorder, monitor) still gets every sample reliably. A state
         or action lost on the way is repaired by the nodes: env_node writes an
         unanswered state again after env_node.resend_ms (then twice as long
         each time, up to 1 s) and an agent answers a state it has answered
         already with the same action. -->
    <data_reader profile_name="airs_step">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>4096</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>4096</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <data_writer profile_name="airs_weights">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="airs_weights">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <data_writer profile_name="airs_heartbeat">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_writer>
    <data_reader profile_name="airs_heartbeat">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
    </data_reader>
  </profiles>
</dds>
