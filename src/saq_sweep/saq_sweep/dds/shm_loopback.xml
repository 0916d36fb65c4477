<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS: shared memory for data between processes on this host, UDPv4 on 127.0.0.1
     only for discovery (and data where shared memory cannot be used).  Shared memory
     never leaves the host.  SAQ's default (saq_sweep/dds/__init__.py, scripts/ros_env.sh);
     config/dds/loopback.xml (UDP only, SAQ_DDS=udp) is the alternative. -->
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
      <maxInitialPeersRange>32</maxInitialPeersRange>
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
        <!-- unicast discovery on 127.0.0.1 only: a metatraffic unicast list of its own
             means no multicast discovery socket at all (Fast DDS "Disabling all
             multicast traffic"); port 0 = the domain's well-known port for this
             participant's id, and each announcement goes to the first 32 ids' ports -->
        <metatrafficUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address><port>0</port></udpv4></locator>
        </metatrafficUnicastLocatorList>
        <initialPeersList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </initialPeersList>
        <!-- announce this participant every 0.5 s (Fast DDS default 3 s): a new
             participant, such as a `ros2` command without its daemon, learns of it
             within that, not seconds later (benchmarks/check_discovery.py, issue 30) -->
        <discovery_config>
          <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
        </discovery_config>
      </builtin>
    </rtps>
  </participant>
</profiles>
