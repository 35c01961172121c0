<?xml version="1.0" encoding="UTF-8"?>
<!--
  Eclipse Cyclone DDS 0.10 configuration for a reader or writer on the same
  host as the Fast DDS nodes of launch/dds_profiles.xml (CYCLONEDDS_URI=file://THIS).

  The nodes talk over shared memory, which Cyclone does not share with Fast
  DDS, and over UDPv4 bound to 127.0.0.1; the loopback interface has no
  multicast, so Cyclone must find them by unicast: it sends its participant
  announcements (SPDP) to 127.0.0.1 on the discovery ports of participant
  indices 0 .. MaxAutoParticipantIndex (Fast DDS's port mapping, which the
  profiles keep: 7410 + 250 domain + 2 index). airs_launch gives its nodes the
  indices 1, 2, ... (a restarted node a new one, up to 119), so the range must
  reach past the number of node starts of the run. A Fast DDS participant that
  hears Cyclone answers at Cyclone's own unicast address.

  ParticipantIndex none: Cyclone takes ephemeral ports of its own and never one
  a node may want. SPDPInterval 1 s: a participant started before the nodes
  finds them within a second (the default is 30 s).
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1" multicast="true"/>
      </Interfaces>
      <AllowMulticast>spdp</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>none</ParticipantIndex>
      <MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
      <SPDPInterval>1s</SPDPInterval>
    </Discovery>
  </Domain>
</CycloneDDS>
