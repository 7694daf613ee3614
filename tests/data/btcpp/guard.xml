<?xml version="1.0" encoding="UTF-8"?>
<!-- Parallels (with and without their counts), Repeat, ForceSuccess and ForceFailure, and a
     subtree used twice. -->
<root BTCPP_format="4" main_tree_to_execute="Guard">
  <BehaviorTree ID="Guard">
    <Parallel success_count="1" failure_count="2">
      <Repeat num_cycles="3">
        <Fallback>
          <SubTree ID="Armed"/>
          <gather_materials/>
          <craft_sword/>
        </Fallback>
      </Repeat>
      <Parallel>
        <ForceSuccess>
          <has_materials/>
        </ForceSuccess>
        <SubTree ID="Armed"/>
      </Parallel>
    </Parallel>
  </BehaviorTree>
  <BehaviorTree ID="Armed">
    <ReactiveSequence>
      <has_sword/>
      <ForceFailure>
        <has_crafting_table/>
      </ForceFailure>
    </ReactiveSequence>
  </BehaviorTree>
</root>
