<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS 2.14 profile for a pipeline split across two computers (scripts/two_hosts.sh,
  docs/lab_guide.md "Two computers"). Load it on BOTH computers:
    export FASTRTPS_DEFAULT_PROFILES_FILE=<this file>
  It makes every participant talk RTPS over UDPv4 alone. Without it Fast DDS also opens its
  shared-memory transport, and two processes that share /dev/shm (two network namespaces of
  one machine, or two containers) would exchange data through it and bypass the network: a
  link cut would then cut nothing.
  Discovery (multicast, static peers, discovery server) is not set here: the launcher sets it
  with ROS_AUTOMATIC_DISCOVERY_RANGE, ROS_STATIC_PEERS or ROS_DISCOVERY_SERVER, which rmw_fastrtps
  applies on top of this profile.
  Ports (RTPS defaults, domain d, participant index i): discovery multicast 7400 + 250 d,
  discovery unicast 7410 + 250 d + 2 i, user multicast 7401 + 250 d, user unicast
  7411 + 250 d + 2 i. A firewall between the computers must pass these UDP ports (and the
  discovery server's, 11811 by default) in both directions.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>aiauv_udpv4</transport_id>
        <type>UDPv4</type>
        <!-- On a real network, name the one interface the vehicle link uses, so that no
             RTPS traffic leaves on another (Wi-Fi, the building's network), e.g.
             <interfaceWhiteList><address>192.168.10.2</address></interfaceWhiteList>
             (this computer's address on that link). Left open here: the network namespaces
             of two_hosts.sh have the veth pair and loopback only. -->
        <!-- Static peers (ROS_STATIC_PEERS, an address without a port) are tried at the
             discovery ports of participant indices 0 .. maxInitialPeersRange - 1 on that address.
             The default, 4, reaches only the first four processes of the other computer, and
             the vehicle computer runs six or more (one a node process). 32 covers any run here. -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="aiauv_udp_only" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>aiauv_udpv4</transport_id>
        </userTransports>
        <!-- false: no shared-memory (nor built-in UDP) transport besides the one above. -->
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
