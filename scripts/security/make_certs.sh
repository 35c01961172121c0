#!/usr/bin/env bash
# DDS-Security material for the AIRS service (docs/security.md).
#
#   scripts/security/make_certs.sh DIR [DOMAIN_IDS]
#
# Writes into DIR:
#   ca.pem, ca.key                   the run's CA: signs identities and both documents
#   <node>.pem, <node>.key           identities of env_node, short_agent_node,
#                                    long_agent_node, learner, airs_launch and intruder
#   governance.xml, governance.p7s   authentication required, discovery, liveliness and
#                                    data encrypted (AES-GCM), read and write access control
#   permissions.xml, permissions.p7s one grant per identity (below)
#   untrusted_ca.pem, untrusted.pem, untrusted.key, untrusted_governance.p7s,
#   untrusted_permissions.p7s        a second CA, an identity it signed and documents it
#                                    signed granting that identity everything (trusted by no node)
#
# Grants (topics of docs/topics.md, in any partition; every grant may subscribe to every airs/ topic):
#   env_node          publishes airs/short_state, step_outcome, long_state, long_outcome
#   short_agent_node  publishes airs/short_action
#   long_agent_node   publishes airs/long_action
#   learner           publishes airs/policy_weights
#   airs_launch       publishes airs/run_control
#   every node        publishes airs/heartbeat
#   intruder          a valid identity whose grant allows nothing (default DENY)
#
# DOMAIN_IDS (default 0-232) is the domain range the grants cover.
# Permissions subject names are written in RFC 2253 order, as Fast DDS
# compares them; both documents are S/MIME signed in text mode.
set -euo pipefail

if [[ $# -lt 1 ]]; then
  echo "usage: $0 DIR [DOMAIN_MIN-DOMAIN_MAX]" >&2
  exit 2
fi
dir=$1
range=${2:-0-232}
dmin=${range%-*}
dmax=${range#*-}
mkdir -p "$dir"
cd "$dir"

nodes=(env_node short_agent_node long_agent_node learner airs_launch intruder)
days=3650
org="/C=ES/O=AIRS service"

ca_conf() {  # $1: file
  cat > "$1" <<'EOF'
[req]
distinguished_name = dn
prompt = no
[dn]
[v3_ca]
basicConstraints = critical, CA:TRUE
keyUsage = critical, keyCertSign, cRLSign, digitalSignature
subjectKeyIdentifier = hash
[v3_id]
basicConstraints = CA:FALSE
keyUsage = critical, digitalSignature, keyAgreement
subjectKeyIdentifier = hash
authorityKeyIdentifier = keyid
EOF
}

new_ca() {  # $1: stem, $2: common name
  openssl ecparam -name prime256v1 -genkey -noout -out "$1.key" 2> /dev/null
  openssl req -new -x509 -sha256 -key "$1.key" -out "$1.pem" -days "$days" \
    -subj "$org/CN=$2" -config ext.cnf -extensions v3_ca
}

new_identity() {  # $1: stem, $2: CA stem
  openssl ecparam -name prime256v1 -genkey -noout -out "$1.key" 2> /dev/null
  openssl req -new -sha256 -key "$1.key" -out "$1.csr" -subj "$org/CN=$1" -config ext.cnf
  openssl x509 -req -sha256 -in "$1.csr" -CA "$2.pem" -CAkey "$2.key" -CAcreateserial -out "$1.pem" \
    -days "$days" -extfile ext.cnf -extensions v3_id 2> /dev/null
  rm -f "$1.csr"
}

ca_conf ext.cnf
new_ca ca "AIRS service CA"
for n in "${nodes[@]}"; do new_identity "$n" ca; done
new_ca untrusted_ca "Untrusted CA"
new_identity untrusted untrusted_ca

cat > governance.xml <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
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

publishes() {  # the topics node $1 may publish, one per line
  case $1 in
    env_node) printf '%s\n' airs/short_state airs/step_outcome airs/long_state airs/long_outcome airs/heartbeat ;;
    short_agent_node) printf '%s\n' airs/short_action airs/heartbeat ;;
    long_agent_node) printf '%s\n' airs/long_action airs/heartbeat ;;
    learner) printf '%s\n' airs/policy_weights airs/heartbeat ;;
    airs_launch) printf '%s\n' airs/run_control airs/heartbeat ;;
  esac
}

{
  cat <<'EOF'
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
EOF
  for n in "${nodes[@]}"; do
    subject=$(openssl x509 -in "$n.pem" -noout -subject -nameopt RFC2253 | sed 's/^subject=//')
    echo "    <grant name=\"${n}_grant\">"
    echo "      <subject_name>$subject</subject_name>"
    echo "      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2035-01-01T00:00:00</not_after></validity>"
    if [[ $n != intruder ]]; then
      echo "      <allow_rule>"
      echo "        <domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>"
      echo "        <publish><topics>"
      while read -r t; do echo "          <topic>$t</topic>"; done < <(publishes "$n")
      echo "        </topics><partitions><partition>*</partition></partitions></publish>"
      echo "        <subscribe><topics><topic>airs/*</topic></topics><partitions><partition>*</partition></partitions></subscribe>"
      echo "      </allow_rule>"
    fi
    echo "      <default>DENY</default>"
    echo "    </grant>"
  done
  echo "  </permissions>"
  echo "</dds>"
} > permissions.xml

# The untrusted CA's own consistent set: its identity may do anything in its
# own documents, which no node of the service trusts.
subject=$(openssl x509 -in untrusted.pem -noout -subject -nameopt RFC2253 | sed 's/^subject=//')
cat > untrusted_permissions.xml <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="untrusted_grant">
      <subject_name>$subject</subject_name>
      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2035-01-01T00:00:00</not_after></validity>
      <allow_rule>
        <domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>
        <publish><topics><topic>*</topic></topics><partitions><partition>*</partition></partitions></publish>
        <subscribe><topics><topic>*</topic></topics><partitions><partition>*</partition></partitions></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
cp governance.xml untrusted_governance.xml

for doc in governance permissions; do
  openssl smime -sign -text -in "$doc.xml" -out "$doc.p7s" -signer ca.pem -inkey ca.key
  openssl smime -sign -text -in "untrusted_$doc.xml" -out "untrusted_$doc.p7s" -signer untrusted_ca.pem -inkey untrusted_ca.key
done
rm -f ext.cnf ca.srl untrusted_ca.srl
echo "make_certs: CA, ${#nodes[@]} identities, governance and permissions in $(pwd)"
