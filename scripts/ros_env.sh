# Sourced by main.sh and test.sh (ROOT set): the ROS environment of every SAQ process.
# Loopback-only Fast DDS and a per-run domain, so parallel runs never see each other.
# (ROS_LOCALHOST_ONLY is deprecated in Jazzy; not relied on.)
export FASTRTPS_DEFAULT_PROFILES_FILE="$ROOT/config/dds/loopback.xml"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
export ROS_DOMAIN_ID="${SAQ_ROS_DOMAIN_ID:-$(( 100 + $$ % 100 ))}"
