# Sourced by main.sh and test.sh (ROOT set): the ROS environment of every SAQ process.
# Loopback-only Fast DDS and a per-run domain, so parallel runs never see each other.
# SAQ_DDS=shm (default): shared memory for data, UDPv4 on 127.0.0.1 for discovery;
# SAQ_DDS=udp: UDPv4 on 127.0.0.1 for both (saq_sweep/dds/__init__.py names the files).
# (ROS_LOCALHOST_ONLY is deprecated in Jazzy; not relied on.)
case "${SAQ_DDS:-shm}" in
  shm) export FASTRTPS_DEFAULT_PROFILES_FILE="$ROOT/config/dds/shm_loopback.xml" ;;
  udp) export FASTRTPS_DEFAULT_PROFILES_FILE="$ROOT/config/dds/loopback.xml" ;;
  *) echo "ros_env: error: SAQ_DDS: '${SAQ_DDS}' is not one of shm, udp" >&2; return 2 2>/dev/null || exit 2 ;;
esac
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
export ROS_DOMAIN_ID="${SAQ_ROS_DOMAIN_ID:-$(( 100 + $$ % 100 ))}"
