<?xml version="1.0" encoding="UTF-8"?>
<!-- mao's default Cyclone DDS 0.10 configuration: loopback only, unicast
     discovery on 127.0.0.1, no multicast on any interface. Built into every
     mao service (used when neither dds_config / - -dds-config nor
     CYCLONEDDS_URI is given), and what every test and local run uses.
     For a multi-host deployment give a configuration with the real
     interface and the peers' addresses instead. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface name="lo" multicast="false"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <EnableMulticastLoopback>false</EnableMulticastLoopback>
    </General>
    <!-- Each receive thread (two per process) fills a receive buffer of
         ReceiveBufferSize before it takes a fresh one and frees the old:
         the default 1 MiB made every process's RSS climb by up to 2 MiB
         over ~12 minutes at 1 kHz before dropping back (bounded, but it
         hid real growth in deploy/soak.sh). 256 KiB bounds that to 0.5 MiB;
         it must stay above ReceiveBufferChunkSize (128 KiB, the largest
         message held while it is received). -->
    <Sizing>
      <ReceiveBufferSize>256KiB</ReceiveBufferSize>
    </Sizing>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
      <Peers><Peer Address="127.0.0.1"/></Peers>
      <LeaseDuration>2s</LeaseDuration>
    </Discovery>
  </Domain>
</CycloneDDS>
