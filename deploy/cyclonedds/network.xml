<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Cyclone DDS: the vendors' standard discovery, for a system that clients
  which are not ours must find (ROS 2 tools, ddsperf, a stock Cyclone or
  Fast DDS program with vendor defaults). Pairs with ../fastdds/network.xml.
  - Discovery as with no configuration at all: the interface Cyclone picks
    by itself (the best multicast-capable non-loopback one, the default
    interface on a usual host), SPDP to 239.255.0.1 (port 7400 + 250 *
    domain).
  - AllowMulticast spdp: multicast for discovery only, user data unicast
    (6 MB images are not multicast onto the network).
  - Large samples as in loopback.xml: 62 kB fragments in 64 kB datagrams,
    4 MB socket buffers, writer watermarks raised for 6 MB samples.
  Needs an interface with multicast (ip link: MULTICAST, UP) and a route for
  239.255.0.1 (`ip route get 239.255.0.1`), as every vendor-default DDS
  program does; deploy/cyclonedds/loopback.xml is the profile without.
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <AllowMulticast>spdp</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
      <FragmentSize>62000B</FragmentSize>
    </General>
    <Internal>
      <Watermarks>
        <WhcHigh>64MB</WhcHigh>
        <WhcHighInit>16MB</WhcHighInit>
        <WhcLow>4MB</WhcLow>
      </Watermarks>
      <SocketReceiveBufferSize min="default" max="4MB"/>
      <SocketSendBufferSize min="default" max="4MB"/>
    </Internal>
  </Domain>
</CycloneDDS>
