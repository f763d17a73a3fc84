<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS participant profile of every hydro process (FASTRTPS_DEFAULT_PROFILES_FILE; scripts/env.sh and
  hydro.graph.processes.Graph set it when the caller has not). One change from Fast DDS's defaults:

  A participant announces itself every 0.5 s and is declared gone 2 s after its last announcement (Fast DDS
  default: every 3 s, gone after 20 s). A process that dies without saying goodbye (SIGKILL, a crash, a
  pulled cable) otherwise stays matched for 20 s, and for those 20 s
    - a stopping node waits for that dead reader's acknowledgements (measured: wait_for_all_acked returned
      after 19.99 s with the default lease, 1.99 s with this one), so every shutdown after a kill ended in
      SIGKILL;
    - a swapped-in modifier keeps listening for the dead one's position_reference publisher before it takes
      over (make-before-break, docs/graph.md), holding the lockstep chain;
    - the graph still lists a dead recorder, so its absence cannot be reported.
  2 s is four announcement periods: a live process must miss four in a row to be dropped (a normal-priority
  process on the loaded two-core machine of the test suite is delayed by milliseconds, not seconds). A
  process dropped in error is matched again at its next announcement, as a late joiner: what was published
  meanwhile reaches its transient-local readers (the recorder's) from the writers' history, not its
  volatile ones.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="hydro_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>2</sec></leaseDuration>
            <leaseAnnouncement><nanosec>500000000</nanosec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <data_writer profile_name="hydro_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
