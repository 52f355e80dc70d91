<?xml version="1.0" encoding="UTF-8" ?>
<!--
  flexlink's default Fast DDS profile: this machine only.
  UDPv4 bound to the loopback interface (127.0.0.1) plus shared memory; the built-in
  transports (UDPv4 on every interface) are off. flexlink_common.node_main,
  scripts/env.sh, run_graph and the tests point FASTRTPS_DEFAULT_PROFILES_FILE and
  FASTDDS_DEFAULT_PROFILES_FILE here unless the user has set them: to put the graph on a
  network, set them to a profile of your own (docs/network.md).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>flexlink_udp_loopback</transport_id>
        <type>UDPv4</type>
        <!-- participants of one domain on this machine that discovery reaches -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>flexlink_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="flexlink_loopback" is_default_profile="true">
      <rtps>
        <builtin>
          <!-- discovery: unicast to this machine's participants, no multicast -->
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
        <userTransports>
          <transport_id>flexlink_shm</transport_id>
          <transport_id>flexlink_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
