<?xml version="1.0" encoding="UTF-8"?>
<!-- A Fast DDS 2.9 participant profile that joins mao's loopback domain the
     way deploy/cyclonedds-loopback.xml does: UDPv4 on 127.0.0.1 only, unicast
     discovery to the peers on 127.0.0.1, no multicast locator at all, no
     shared memory. Fast DDS's defaults would announce on 239.255.0.1 from
     every interface.
     - participantID 58: a fixed index inside Cyclone's range
       (MaxAutoParticipantIndex 60), so mao's Cyclone participants, which send
       their SPDP announcements to the ports of indices 0..60 on 127.0.0.1,
       reach this one. Start one Fast DDS process with it at a time (or give
       each another participantID).
     - maxInitialPeersRange 61: the initial peer 127.0.0.1 is expanded to the
       SPDP ports of participant ids 0..60, where Cyclone's participants listen.
     Use: FASTRTPS_DEFAULT_PROFILES_FILE=deploy/fastdds-loopback.xml, or load
     it and create the participant with profile "mao_loopback"
     (tests/fastdds/fastdds_peer.cpp). -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>mao_udp_lo</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
        <maxInitialPeersRange>61</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="mao_loopback" is_default_profile="true">
      <rtps>
        <participantID>58</participantID>
        <userTransports><transport_id>mao_udp_lo</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </defaultUnicastLocatorList>
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
