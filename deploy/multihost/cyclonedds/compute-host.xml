<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Cyclone DDS on the "compute" vehicle computer (198.18.0.2) of the two-host recipe
  (docs/deploy.md): that interface only, unicast discovery to both hosts.
  Pairs with ../fastdds/compute-host.xml for mixed-vendor deployments.
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="198.18.0.2"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
      <FragmentSize>62000B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="198.18.0.2"/>
        <Peer address="198.18.0.1"/>
      </Peers>
    </Discovery>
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
