<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS: the vendors' standard discovery, for a system that clients which
  are not ours must find (ROS 2 tools, ddsperf, a stock Fast DDS or Cyclone
  program with vendor defaults). Pairs with ../cyclonedds/network.xml.
  - Discovery as with no configuration at all: SPDP to the multicast group
    239.255.0.1 (port 7400 + 250 * domain), unicast discovery and data on
    the well-known ports of the participant id (7410/7411 + 250 * domain +
    2 * id), every interface (no whitelist; Fast DDS announces its
    non-loopback addresses).
  - UDPv4 only, no shared memory: it is Fast DDS-only, and a Fast DDS and a
    Cyclone process must meet on the wire.
  - User data unicast; 4 MB socket buffers for 6 MB images (the only change
    from the vendor defaults).
  Needs an interface with multicast (ip link: MULTICAST, UP) and a route for
  239.255.0.1 (`ip route get 239.255.0.1`), as every vendor-default DDS
  program does; deploy/fastdds/loopback-udp.xml is the profile without.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>omnislam_network_udp</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="omnislam_network">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>omnislam_network_udp</transport_id>
        </userTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
