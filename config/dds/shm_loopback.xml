<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS: shared memory for data between processes on this host, UDPv4 on 127.0.0.1
     only for discovery (and data where shared memory cannot be used).  Shared memory
     never leaves the host.  Use with FASTRTPS_DEFAULT_PROFILES_FILE=config/dds/shm_loopback.xml;
     config/dds/loopback.xml (UDP only) stays the default. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>shm</transport_id>
      <type>SHM</type>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>udp_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="shm_data_loopback_discovery" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>shm</transport_id>
        <transport_id>udp_loopback</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <initialPeersList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </initialPeersList>
      </builtin>
    </rtps>
  </participant>
</profiles>
