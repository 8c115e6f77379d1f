<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS: UDPv4 on the loopback interface only, unicast discovery.
  For tests, cross-vendor interop (Cyclone: ../cyclonedds/loopback.xml) and
  single-host runs that must not touch any other network. No shared memory:
  it is Fast DDS-only and interop tests must use the wire.
  Participants find each other by sending discovery to 127.0.0.1 on the
  ports of participant ids 0..maxInitialPeersRange-1 (Cyclone uses the same
  port mapping: 7400 + 250*domain + 10 + 2*id).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>omnislam_loopback_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <maxInitialPeersRange>40</maxInitialPeersRange>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="omnislam" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>omnislam_loopback_udp</transport_id>
        </userTransports>
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>
  </profiles>
</dds>
