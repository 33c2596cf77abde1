<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS 2.9 on loopback only, to meet armada's Cyclone services (interface lo, no
     multicast, peer 127.0.0.1, participant indices up to 60). Load it with
     load_XML_profiles_file() (or load_profiles() with FASTRTPS_DEFAULT_PROFILES_FILE) before
     get_default_participant_qos() / creating the participant. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>armada_loopback_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
        <!-- Optional: SPDP to the discovery ports of participant indices 0..63, not only
             0..3. Cyclone finds Fast DDS anyway (it probes indices 0..60 of its peer), and
             runs of 11 processes were discovered without it. -->
        <maxInitialPeersRange>64</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="armada_loopback" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports><transport_id>armada_loopback_udp</transport_id></userTransports>
        <builtin>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
