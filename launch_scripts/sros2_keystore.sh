#!/usr/bin/env bash
# Creates an SROS2 keystore for uav_aoi_planner with openssl only, in the layout `ros2 security`
# writes (so either tool's keystore serves either's users):
#
#   KEYSTORE/public/ca.cert.pem            the CA (EC P-256, CN=sros2CA), and identity_ca.cert.pem
#                                          and permissions_ca.cert.pem, links to it
#   KEYSTORE/private/ca.key.pem            its key (PKCS#8), with identity_ca.key.pem and
#                                          permissions_ca.key.pem linked to it
#   KEYSTORE/enclaves/governance.{xml,p7s} SROS2's default governance (authenticated participants
#                                          only, discovery, liveliness and data encrypted)
#   KEYSTORE/enclaves/<enclave>/           cert.pem, key.pem, permissions.{xml,p7s} and links to
#                                          the CA certificates and the governance
#
# Enclaves, each with permissions from this node's topics and services (docs/SECURITY.md):
#   <namespace>/<node>   the planner: takes reports, UAV states and batteries, publishes plans,
#                        path, markers, /diagnostics, answers its services
#   /operator            reports clusters, reads plans and /diagnostics, calls the services
#   <uav namespace>/uav  per UAV (each --fleet name, or the planner's namespace): publishes its
#                        state and battery, reads its plan
# Every enclave may also use what every ROS 2 participant uses: ros_discovery_info, rosout,
# parameter_events. An existing CA and governance are kept; existing enclaves are left as they
# are (delete one to make it again).
#
# Usage: launch_scripts/sros2_keystore.sh KEYSTORE [--namespace /uav] [--node uav_aoi_planner]
#            [--fleet uav1,uav2,...] [--domain ID] [--days N]
set -euo pipefail

usage() {
    sed -n '/^# Usage:/,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//' >&2
    exit 2
}

[[ $# -ge 1 && $1 != -* ]] || usage
keystore=$1
shift
namespace=/uav
node=uav_aoi_planner
fleet=""
domain=${ROS_DOMAIN_ID:-0}
days=3650
while [[ $# -gt 0 ]]; do
    case $1 in
        --namespace) namespace=$2 ;;
        --node) node=$2 ;;
        --fleet) fleet=$2 ;;
        --domain) domain=$2 ;;
        --days) days=$2 ;;
        *) usage ;;
    esac
    shift 2 || usage
done
[[ $namespace == /* ]] || { echo "--namespace $namespace: must start with /" >&2; exit 2; }
namespace=${namespace%/}
[[ $domain =~ ^[0-9]+$ && $domain -le 232 ]] || { echo "--domain $domain: must be 0..232" >&2; exit 2; }
[[ $days =~ ^[0-9]+$ && $days -ge 1 ]] || { echo "--days $days: must be a whole number >= 1" >&2; exit 2; }
command -v openssl > /dev/null || { echo "openssl is not installed" >&2; exit 1; }

public=$keystore/public
private=$keystore/private
enclaves=$keystore/enclaves
mkdir -p "$public" "$private" "$enclaves"
chmod 700 "$private"

# A certificate for the distinguished name CN=$2, signed by the CA (self-signed with "ca").
sign_certificate() {
    local key=$1 common_name=$2 out=$3 kind=$4
    local config
    config=$(mktemp)
    # A config file, not -subj: enclave names contain slashes, which -subj would split on.
    cat > "$config" <<EOF
[req]
prompt = no
distinguished_name = subject
[subject]
CN = $common_name
[ca]
basicConstraints = critical, CA:TRUE, pathlen:1
[enclave]
basicConstraints = CA:FALSE
EOF
    if [[ $kind == ca ]]; then
        openssl req -new -x509 -key "$key" -config "$config" -extensions ca -sha256 \
            -days "$days" -out "$out"
    else
        openssl req -new -key "$key" -config "$config" |
            openssl x509 -req -CA "$public/ca.cert.pem" -CAkey "$private/ca.key.pem" \
                -CAcreateserial -CAserial "$private/ca.srl" -extfile "$config" \
                -extensions enclave -sha256 -days "$days" -out "$out" 2> /dev/null
    fi
    rm -f "$config"
}

new_key() {
    (umask 077 && openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$1")
}

# S/MIME, clear-signed with the permissions CA, as sros2 signs governance and permissions.
sign_document() {
    openssl smime -sign -text -md sha256 -in "$1" -out "$2" \
        -signer "$public/permissions_ca.cert.pem" -inkey "$private/permissions_ca.key.pem"
}

if [[ ! -f $private/ca.key.pem || ! -f $public/ca.cert.pem ]]; then
    new_key "$private/ca.key.pem"
    sign_certificate "$private/ca.key.pem" sros2CA "$public/ca.cert.pem" ca
    for role in identity_ca permissions_ca; do
        ln -sf ca.cert.pem "$public/$role.cert.pem"
        ln -sf ca.key.pem "$private/$role.key.pem"
    done
fi

if [[ ! -f $enclaves/governance.p7s ]]; then
    cat > "$enclaves/governance.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
    <domain_access_rules>
        <domain_rule>
            <domains>
              <id>$domain</id>
            </domains>
            <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
            <enable_join_access_control>true</enable_join_access_control>
            <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
            <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
            <rtps_protection_kind>SIGN</rtps_protection_kind>
            <topic_access_rules>
                <topic_rule>
                    <topic_expression>*</topic_expression>
                    <enable_discovery_protection>true</enable_discovery_protection>
                    <enable_liveliness_protection>true</enable_liveliness_protection>
                    <enable_read_access_control>true</enable_read_access_control>
                    <enable_write_access_control>true</enable_write_access_control>
                    <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
                    <data_protection_kind>ENCRYPT</data_protection_kind>
                </topic_rule>
            </topic_access_rules>
        </domain_rule>
    </domain_access_rules>
</dds>
EOF
    sign_document "$enclaves/governance.xml" "$enclaves/governance.p7s"
fi

# The topics of the node (see src/interfaces/topics.rs); a UAV's live in its namespace.
uav_namespaces=()
if [[ -n $fleet ]]; then
    IFS=, read -r -a names <<< "$fleet"
    for name in "${names[@]}"; do
        [[ $name =~ ^[A-Za-z][A-Za-z0-9_]*$ ]] || { echo "--fleet: bad UAV name '$name'" >&2; exit 2; }
        uav_namespaces+=("/$name")
    done
else
    uav_namespaces=("$namespace")
fi
services=(replan clear describe_parameters get_parameter_types get_parameters list_parameters
    set_parameters set_parameters_atomically change_state get_state get_available_states
    get_available_transitions get_transition_graph)

# <topic> elements for the ROS names given.
topics_xml() {
    local name
    for name in "$@"; do
        printf '            <topic>%s</topic>\n' "$name"
    done
}

# One enclave: name, then "publish:" topics... "subscribe:" topics... (DDS topic names).
make_enclave() {
    local enclave=$1
    shift
    local dir=$enclaves${enclave}
    if [[ -f $dir/permissions.p7s ]]; then
        return
    fi
    mkdir -p "$dir"
    local up
    up=$(realpath --relative-to="$dir" "$keystore")
    ln -sf "$up/public/identity_ca.cert.pem" "$dir/identity_ca.cert.pem"
    ln -sf "$up/public/permissions_ca.cert.pem" "$dir/permissions_ca.cert.pem"
    ln -sf "$(realpath --relative-to="$dir" "$enclaves")/governance.p7s" "$dir/governance.p7s"
    new_key "$dir/key.pem"
    sign_certificate "$dir/key.pem" "$enclave" "$dir/cert.pem" enclave
    local publish=() subscribe=() side=publish item
    for item in "$@"; do
        case $item in
            publish: | subscribe:) side=${item%:} ;;
            *) if [[ $side == publish ]]; then publish+=("$item"); else subscribe+=("$item"); fi ;;
        esac
    done
    # The certificate's validity, in the form DDS permissions take.
    local not_before not_after
    not_before=$(date -u -d "$(openssl x509 -in "$dir/cert.pem" -noout -startdate | cut -d= -f2)" +%Y-%m-%dT%H:%M:%S)
    not_after=$(date -u -d "$(openssl x509 -in "$dir/cert.pem" -noout -enddate | cut -d= -f2)" +%Y-%m-%dT%H:%M:%S)
    {
        cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$enclave">
      <subject_name>CN=$enclave</subject_name>
      <validity>
        <not_before>$not_before</not_before>
        <not_after>$not_after</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id>$domain</id>
        </domains>
        <publish>
          <topics>
EOF
        topics_xml "${publish[@]}"
        cat <<EOF
          </topics>
        </publish>
        <subscribe>
          <topics>
EOF
        topics_xml "${subscribe[@]}"
        cat <<EOF
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
    } > "$dir/permissions.xml"
    sign_document "$dir/permissions.xml" "$dir/permissions.p7s"
    echo "$enclave"
}

# What every ROS 2 participant publishes and reads (ros2-client opens /clock on every node, for
# use_sim_time).
common=(publish: ros_discovery_info rt/rosout rt/parameter_events
    subscribe: ros_discovery_info rt/parameter_events rt/clock)
planner=$namespace/$node
served_requests=() served_replies=()
for service in "${services[@]}"; do
    served_requests+=("rq$planner/${service}Request")
    served_replies+=("rr$planner/${service}Reply")
done
plans=() uav_inputs=()
for uav in "${uav_namespaces[@]}"; do
    plans+=("rt$uav/plan" "rt$uav/plan_path" "rt$uav/plan_markers")
    uav_inputs+=("rt$uav/uav_state" "rt$uav/battery_state")
done
fleet_plan=()
[[ -n $fleet ]] && fleet_plan=("rt$namespace/fleet_plan")

make_enclave "$planner" "${common[@]}" \
    publish: "${plans[@]}" "${fleet_plan[@]}" rt/diagnostics "rt$planner/transition_event" \
    "${served_replies[@]}" \
    subscribe: "rt$namespace/cluster_reports" "${uav_inputs[@]}" "${served_requests[@]}"
make_enclave /operator "${common[@]}" \
    publish: "rt$namespace/cluster_reports" "${served_requests[@]}" \
    subscribe: "${plans[@]}" "${fleet_plan[@]}" rt/diagnostics rt/rosout \
    "rt$planner/transition_event" "${served_replies[@]}"
for uav in "${uav_namespaces[@]}"; do
    make_enclave "$uav/uav" "${common[@]}" \
        publish: "rt$uav/uav_state" "rt$uav/battery_state" \
        subscribe: "rt$uav/plan" "rt$uav/plan_path" "rt$uav/plan_markers"
done
