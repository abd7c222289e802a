<?xml version="1.0" encoding="UTF-8" ?>
<!-- IMAP's default Fast DDS profile, set by env.sh (FASTRTPS_DEFAULT_PROFILES_FILE, the variable
     of Fast DDS 2.x in ROS 2 Jazzy, and FASTDDS_DEFAULT_PROFILES_FILE) unless you set your own.
     Every participant talks over shared memory and UDPv4 on 127.0.0.1 only, and discovers the
     others by unicast on 127.0.0.1 (no multicast), so no socket of a module is bound to another
     interface. env.sh then sets ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT: the rmw keeps these
     settings (its LOCALHOST range adds a UDP transport of its own on every interface).
     To open the graph to a robot network: see README.md, "DDS on a network". -->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>imap_udp_localhost</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <!-- participants of one domain on this machine reached by the initial peer below -->
        <maxInitialPeersRange>64</maxInitialPeersRange>
      </transport_descriptor>
      <transport_descriptor>
        <!-- shared memory for the modules of one machine (no socket). Large samples (a 16k-face
             mesh is ~0.4 MB, ObjMod's whole poster a few MB) pass through each participant's
             segment in fragments: 8 MiB holds several at once (the default 512 KiB holds one) -->
        <transport_id>imap_shm</transport_id>
        <type>SHM</type>
        <segment_size>8388608</segment_size>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="imap_localhost" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>imap_shm</transport_id>
          <transport_id>imap_udp_localhost</transport_id>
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
