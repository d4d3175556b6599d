#!/usr/bin/env bash
# Makes a self-contained DDS-Security test setup (NOT for production):
#   <out>/ca.pem, ca.key          one CA, used as identity CA and permissions CA
#   <out>/<name>.pem, <name>.key  one identity per participant name (ECDSA P-256)
#   <out>/governance.xml/.p7s     authentication, access control and encryption required
#   <out>/permissions.xml/.p7s    each named identity may publish and subscribe every topic
#                                 on domains 0-232; anything else is denied
# Usage: scripts/make_test_certs.sh <out-dir> [names...]   (default names: controller sim)
# The subject of <name> is "CN=<name>,O=mppi,C=ZZ" (RFC 2253 order, no spaces: Fast DDS
# refuses anything else without saying why). Needs the openssl command line tool.
set -euo pipefail
out=${1:?usage: make_test_certs.sh <out-dir> [names...]}
shift || true
names=("$@")
[[ ${#names[@]} -gt 0 ]] || names=(controller sim)
command -v openssl >/dev/null || { echo "make_test_certs.sh: openssl not found (apt-get install openssl)" >&2; exit 1; }
mkdir -p "$out"
cd "$out"
days=3650

openssl ecparam -name prime256v1 -genkey -noout -out ca.key 2>/dev/null
openssl req -x509 -new -key ca.key -sha256 -days "$days" -subj "/C=ZZ/O=mppi/CN=mppi test CA" -out ca.pem

for n in "${names[@]}"; do
  openssl ecparam -name prime256v1 -genkey -noout -out "$n.key" 2>/dev/null
  openssl req -new -key "$n.key" -subj "/C=ZZ/O=mppi/CN=$n" -out "$n.csr"
  openssl x509 -req -in "$n.csr" -CA ca.pem -CAkey ca.key -CAcreateserial -sha256 -days "$days" \
    -out "$n.pem" 2>/dev/null
  rm -f "$n.csr"
done

cat > governance.xml <<'XML'
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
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
XML

{
  echo '<?xml version="1.0" encoding="UTF-8"?>'
  echo '<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"'
  echo '     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">'
  echo '  <permissions>'
  for n in "${names[@]}"; do
    cat <<XML
    <grant name="${n}_grant">
      <subject_name>CN=${n},O=mppi,C=ZZ</subject_name>
      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2040-01-01T00:00:00</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>232</max></id_range></domains>
        <publish><topics><topic>*</topic></topics></publish>
        <subscribe><topics><topic>*</topic></topics></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
XML
  done
  echo '  </permissions>'
  echo '</dds>'
} > permissions.xml

openssl smime -sign -in governance.xml -text -out governance.p7s -signer ca.pem -inkey ca.key
openssl smime -sign -in permissions.xml -text -out permissions.p7s -signer ca.pem -inkey ca.key
echo "make_test_certs.sh: wrote CA, identities (${names[*]}), governance.p7s and permissions.p7s to $PWD"
