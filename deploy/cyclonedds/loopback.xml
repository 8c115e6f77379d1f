<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Cyclone DDS: loopback only, unicast discovery (lo has no multicast).
  Pairs with ../fastdds/loopback-udp.xml for cross-vendor runs.
  Large samples (6 MB images) go as 62 kB fragments in 64 kB datagrams.
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
      <FragmentSize>62000B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
    <Internal>
      <!-- Unacknowledged bytes a writer may have in flight before it waits:
           the default (500 kB) throttles every 6 MB image to one ack round. -->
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
