#!/usr/bin/env bash
# launch_scripts/sros2_keystore.sh: the sros2 layout, certificates and signatures that openssl
# verifies, SROS2's default governance, permissions from the node's topics (who may publish
# what), refusal of a tampered file, re-runs that keep what exists, and bad arguments named.
set -euo pipefail
cd "$(dirname "$0")/.."
script=launch_scripts/sros2_keystore.sh
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
check() {
    local what=$1
    shift
    if "$@" > /dev/null 2>&1; then
        echo "ok: $what"
    else
        echo "FAILED: $what"
        failures=$((failures + 1))
    fi
}

ks=$work/keystore
"$script" "$ks" --fleet uav1,uav2 --domain 7 > "$work/made"
check "the enclaves made are listed" \
    diff <(printf '%s\n' /uav/uav_aoi_planner /operator /uav1/uav /uav2/uav) "$work/made"

for role in identity_ca permissions_ca; do
    check "public/$role.cert.pem is the CA" test "$(readlink "$ks/public/$role.cert.pem")" = ca.cert.pem
    check "private/$role.key.pem is the CA's key" test "$(readlink "$ks/private/$role.key.pem")" = ca.key.pem
done
check "the CA is CN=sros2CA, a CA" bash -c \
    "openssl x509 -in '$ks/public/ca.cert.pem' -noout -subject | grep -q 'CN = sros2CA' &&
     openssl x509 -in '$ks/public/ca.cert.pem' -noout -ext basicConstraints | grep -q 'CA:TRUE'"
check "private/ is private" test "$(stat -c %a "$ks/private")" = 700

# The XML a signed file holds, once openssl verified its signature by the permissions CA.
signed_content() {
    openssl smime -verify -text -in "$1" -CAfile "$ks/public/permissions_ca.cert.pem" 2> /dev/null |
        tr -d '\r'
}
check "governance.p7s verifies and holds governance.xml" \
    cmp <(signed_content "$ks/enclaves/governance.p7s") "$ks/enclaves/governance.xml"
check "the governance is SROS2's default for domain 7" python3 - "$ks/enclaves/governance.xml" <<'EOF'
import sys, xml.etree.ElementTree as ET
rule = ET.parse(sys.argv[1]).getroot().find("domain_access_rules/domain_rule")
topic = rule.find("topic_access_rules/topic_rule")
expected = {
    "domains/id": "7", "allow_unauthenticated_participants": "false",
    "enable_join_access_control": "true", "discovery_protection_kind": "ENCRYPT",
    "liveliness_protection_kind": "ENCRYPT", "rtps_protection_kind": "SIGN",
}
assert all(rule.find(k).text == v for k, v in expected.items())
topic_expected = {
    "topic_expression": "*", "enable_read_access_control": "true",
    "enable_write_access_control": "true", "metadata_protection_kind": "ENCRYPT",
    "data_protection_kind": "ENCRYPT",
}
assert all(topic.find(k).text == v for k, v in topic_expected.items())
EOF

for enclave in /uav/uav_aoi_planner /operator /uav1/uav /uav2/uav; do
    dir=$ks/enclaves$enclave
    check "$enclave: cert.pem verifies against the identity CA" \
        openssl verify -CAfile "$ks/public/identity_ca.cert.pem" "$dir/cert.pem"
    check "$enclave: its subject is CN=$enclave" bash -c \
        "openssl x509 -in '$dir/cert.pem' -noout -subject -nameopt RFC2253 | grep -qx 'subject=CN=$enclave'"
    check "$enclave: key.pem is a PKCS#8 P-256 key of cert.pem" bash -c \
        "head -1 '$dir/key.pem' | grep -q 'BEGIN PRIVATE KEY' &&
         openssl pkey -in '$dir/key.pem' -noout -text | grep -q prime256v1 &&
         test \"\$(openssl pkey -in '$dir/key.pem' -pubout)\" = \"\$(openssl x509 -in '$dir/cert.pem' -noout -pubkey)\""
    for link in identity_ca.cert.pem permissions_ca.cert.pem governance.p7s; do
        check "$enclave: $link links into the keystore" test -L "$dir/$link" -a -s "$dir/$link"
    done
    check "$enclave: permissions.p7s verifies and holds permissions.xml" \
        cmp <(signed_content "$dir/permissions.p7s") "$dir/permissions.xml"
done

# Whether enclave $1 may publish ($2 = publish) or subscribe ($2 = subscribe) the DDS topic $3.
allowed() {
    python3 - "$ks/enclaves$1/permissions.xml" "$2" "$3" "$1" <<'EOF'
import sys, xml.etree.ElementTree as ET
path, side, topic, enclave = sys.argv[1:]
grant = ET.parse(path).getroot().find("permissions/grant")
assert grant.find("subject_name").text == "CN=" + enclave and grant.find("default").text == "DENY"
rule = grant.find("allow_rule")
assert rule.find("domains/id").text == "7"
names = [t.text for t in rule.findall(side + "/topics/topic")]
sys.exit(0 if topic in names else 1)
EOF
}
may() { check "$1 may $2 $3" allowed "$@"; }
not_allowed() { ! allowed "$@"; }
may_not() { check "$1 may not $2 $3" not_allowed "$@"; }
may /operator publish rt/uav/cluster_reports
may /operator publish rq/uav/uav_aoi_planner/replanRequest
may /operator subscribe rt/uav1/plan
may /uav/uav_aoi_planner subscribe rt/uav/cluster_reports
may /uav/uav_aoi_planner subscribe rt/uav2/battery_state
may /uav/uav_aoi_planner publish rt/uav/fleet_plan
may /uav/uav_aoi_planner publish rr/uav/uav_aoi_planner/set_parametersReply
may /uav/uav_aoi_planner publish rt/uav/uav_aoi_planner/transition_event
may /operator publish rq/uav/uav_aoi_planner/change_stateRequest
may /operator subscribe rt/uav/uav_aoi_planner/transition_event
may /uav1/uav publish rt/uav1/uav_state
may /uav1/uav subscribe rt/uav1/plan
may_not /uav1/uav publish rt/uav/cluster_reports
may_not /uav1/uav publish rt/uav2/uav_state
may_not /uav1/uav publish rq/uav/uav_aoi_planner/clearRequest
may_not /uav1/uav subscribe rt/uav2/plan
may_not /operator publish rt/uav1/plan
may_not /operator publish rt/uav1/uav_state

tampered=$work/tampered.p7s
sed 's/ENCRYPT/NONE/' "$ks/enclaves/governance.p7s" > "$tampered"
check "a tampered governance.p7s does not verify" bash -c \
    "! openssl smime -verify -text -in '$tampered' -CAfile '$ks/public/permissions_ca.cert.pem'"
other=$work/other
"$script" "$other" > /dev/null
check "an identity from another CA does not verify" bash -c \
    "! openssl verify -CAfile '$ks/public/identity_ca.cert.pem' '$other/enclaves/operator/cert.pem'"

before=$(sha256sum "$ks/public/ca.cert.pem" "$ks/enclaves/governance.p7s" "$ks/enclaves/uav1/uav/cert.pem")
"$script" "$ks" --fleet uav1,uav2,uav3 --domain 7 > "$work/again"
check "a re-run keeps the CA, the governance and existing enclaves" \
    test "$before" = "$(sha256sum "$ks/public/ca.cert.pem" "$ks/enclaves/governance.p7s" "$ks/enclaves/uav1/uav/cert.pem")"
check "a re-run makes only the new UAV's enclave" diff <(echo /uav3/uav) "$work/again"
check "the new UAV's certificate verifies" \
    openssl verify -CAfile "$ks/public/identity_ca.cert.pem" "$ks/enclaves/uav3/uav/cert.pem"

refused() {
    local expected=$1
    shift
    local out
    out=$("$script" "$work/refused" "$@" 2>&1) && return 1
    grep -q -- "$expected" <<< "$out"
}
check "--namespace without a slash is refused by name" refused "--namespace uav" --namespace uav
check "a bad UAV name is refused by name" refused "bad UAV name" --fleet "uav1,two words"
check "a bad domain is refused by name" refused "--domain 999" --domain 999
usage_only() {
    local out
    out=$("$script" 2>&1) && return 1
    grep -q "Usage:" <<< "$out"
}
check "no keystore argument prints the usage" usage_only

echo "$failures failed"
[[ $failures -eq 0 ]]
