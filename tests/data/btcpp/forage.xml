<?xml version="1.0" encoding="UTF-8"?>
<!-- A hand-written minecraft forager in BehaviorTree.CPP's format 4: memory and reactive
     composites, retries, a timeout, an inverter, a subtree, and leaves written both ways. -->
<root BTCPP_format="4" main_tree_to_execute="Forager">
  <BehaviorTree ID="Forager">
    <ReactiveSequence name="stay safe, then eat">
      <ReactiveFallback>
        <Condition ID="safe_from_fire"/>
        <Action ID="escape_fire"/>
      </ReactiveFallback>
      <ReactiveFallback>
        <safe_from_hostiles/>
        <defeat_hostile/>
      </ReactiveFallback>
      <Fallback>
        <not_hungry/>
        <SubTree ID="GetFood"/>
      </Fallback>
    </ReactiveSequence>
  </BehaviorTree>
  <BehaviorTree ID="GetFood">
    <Sequence>
      <Timeout msec="3000">
        <ReactiveFallback>
          <can_see_cow/>
          <search_for_cow/>
        </ReactiveFallback>
      </Timeout>
      <RetryUntilSuccessful num_attempts="2">
        <chase_cow/>
      </RetryUntilSuccessful>
      <Inverter>
        <Inverter>
          <close_to_cow/>
        </Inverter>
      </Inverter>
      <eat/>
    </Sequence>
  </BehaviorTree>
  <TreeNodesModel>
    <Condition ID="safe_from_fire"/>
    <Action ID="escape_fire"/>
  </TreeNodesModel>
</root>
