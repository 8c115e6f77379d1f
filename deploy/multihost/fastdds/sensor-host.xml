<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS on the "sensor" vehicle computer (198.18.0.1) of the two-host recipe
  (docs/deploy.md): UDPv4 on that interface only, unicast discovery to both
  hosts (explicit peers: no multicast needed on the vehicle network).
  Edit the addresses for your network; 198.18.0.0/15 is the benchmarking
  range the multi-host test uses on a veth pair between two namespaces.
  Participants find each other on the ports of participant ids
  0..maxInitialPeersRange-1 (the same mapping Cyclone uses).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>omnislam_udp_sensor</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>198.18.0.1</address>
        </interfaceWhiteList>
        <maxInitialPeersRange>40</maxInitialPeersRange>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="omnislam_sensor" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>omnislam_udp_sensor</transport_id>
        </userTransports>
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>198.18.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>198.18.0.1</address></udpv4></locator>
            <locator><udpv4><address>198.18.0.2</address></udpv4></locator>
          </initialPeersList>
        </builtin>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>198.18.0.1</address></udpv4></locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>
  </profiles>
</dds>
